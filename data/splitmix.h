// splitmix64 finaliser: a portable 64-bit mix for deriving seeds (std distributions differ between
// standard libraries, so every seeded choice in data/ starts from this).
#pragma once

#include <cstdint>

namespace motif::data {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace motif::data
