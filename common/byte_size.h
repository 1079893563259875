// Sizes as users write them: "5GB", "500MB", "64KB", "2GiB", "123" (bytes). Decimal units like HF's
// max_shard_size ("5GB" = 5·10⁹ bytes), binary ones with an "i" (KiB, MiB, GiB, TiB).
#pragma once

#include <cstdint>
#include <string>

namespace motif {

// Throws ConfigError naming `option` for anything else (no number, unknown unit, zero, overflow).
uint64_t parse_byte_size(const std::string& text, const std::string& option);

// 13486927872 → "13.49 GB" (decimal, as parse_byte_size reads it back within rounding).
std::string format_byte_size(uint64_t bytes);

}  // namespace motif
