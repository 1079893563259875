// Portable 64-bit hashes, the same on every standard library and CPU (std::hash and the std
// distributions are not): seeds for every seeded choice (splitmix64), stable keys from text
// (fnv1a64), and their fixed-width hex spelling in file names and caches.
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <string>

namespace motif {

// The splitmix64 generator's step and finaliser: golden-ratio increment, then three xor-shift-multiply rounds.
inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// FNV-1a over the bytes of `text` (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
inline uint64_t fnv1a64(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// 16 lowercase hex digits.
inline std::string hex64(uint64_t h) { return fmt::format("{:016x}", h); }

}  // namespace motif
