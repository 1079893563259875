// String predicates C++17 lacks (std::string::starts_with / ends_with arrive in C++20).
#pragma once

#include <string>

namespace motif {

inline bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

inline bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The first line of a message (LibTorch's and OpenCV's carry backtraces and source excerpts).
inline std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace motif
