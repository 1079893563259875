#include "common/byte_size.h"

#include <cctype>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "common/error.h"

namespace motif {

uint64_t parse_byte_size(const std::string& text, const std::string& option) {
  const auto fail = [&] {
    return ConfigError(fmt::format("{} '{}': expected a size such as 5GB, 500MB, 64KB or 2GiB", option, text));
  };
  size_t i = 0;
  uint64_t number = 0;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
    const uint64_t digit = static_cast<uint64_t>(text[i] - '0');
    if (number > (std::numeric_limits<uint64_t>::max() - digit) / 10) throw fail();
    number = number * 10 + digit;
    ++i;
  }
  if (i == 0 || number == 0) throw fail();
  std::string unit = text.substr(i);
  for (auto& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  static const std::pair<const char*, uint64_t> kUnits[] = {
      {"", 1},          {"B", 1},
      {"KB", 1000ULL},  {"MB", 1000ULL * 1000},        {"GB", 1000ULL * 1000 * 1000},        {"TB", 1000ULL * 1000 * 1000 * 1000},
      {"KIB", 1ULL << 10}, {"MIB", 1ULL << 20},        {"GIB", 1ULL << 30},                 {"TIB", 1ULL << 40}};
  for (const auto& [name, scale] : kUnits) {
    if (unit != name) continue;
    if (number > std::numeric_limits<uint64_t>::max() / scale) throw fail();
    return number * scale;
  }
  throw fail();
}

std::string format_byte_size(uint64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b >= 1e9) return fmt::format("{:.2f} GB", b / 1e9);
  if (b >= 1e6) return fmt::format("{:.2f} MB", b / 1e6);
  if (b >= 1e3) return fmt::format("{:.2f} KB", b / 1e3);
  return fmt::format("{} B", bytes);
}

}  // namespace motif
