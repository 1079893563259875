// An enum's spellings in configs and on the command line, one table per enum beside its
// definition: parse_enum reads a spelling (a clear error listing the choices otherwise, never a
// silent default), enum_name prints the value back the same way.
//
//   enum class LossMode { kAnswer, kLlava };
//   inline constexpr EnumName<LossMode> kLossModes[] = {{"answer", LossMode::kAnswer}, {"llava", LossMode::kLlava}};
//   parse_enum("llava", kLossModes, "train.loss")   // LossMode::kLlava
#pragma once

#include <fmt/format.h>

#include <cstddef>
#include <string>

#include "common/error.h"

namespace motif {

template <typename E>
struct EnumName {
  const char* name;
  E value;
};

// "a, b or c"
template <typename E, size_t N>
std::string enum_choices(const EnumName<E> (&names)[N]) {
  std::string out;
  for (size_t i = 0; i < N; ++i) out += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(names[i].name);
  return out;
}

// Throws ConfigError "WHERE: expected a, b or c, got \"x\"".
template <typename E, size_t N>
E parse_enum(const std::string& text, const EnumName<E> (&names)[N], const std::string& where) {
  for (const auto& n : names) {
    if (text == n.name) return n.value;
  }
  throw ConfigError(fmt::format("{}: expected {}, got \"{}\"", where, enum_choices(names), text));
}

template <typename E, size_t N>
const char* enum_name(E value, const EnumName<E> (&names)[N]) {
  for (const auto& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

}  // namespace motif
