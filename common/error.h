// Error types and checks used across motif. Messages name the object (file, tensor, key),
// what was expected and what was found. Only main() catches.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace motif {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad YAML, bad command-line values, inconsistent model dimensions. main() exits 2.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// Checkpoint / safetensors / pickle problems: missing, truncated, wrong shape or dtype.
class WeightError : public Error {
 public:
  using Error::Error;
};

// Manifests, images, videos, HDF5 shards.
class DataError : public Error {
 public:
  using Error::Error;
};

namespace detail {
[[noreturn]] void throw_check_failure(const char* file, int line, const char* cond,
                                      const std::string& message);
}  // namespace detail

}  // namespace motif

// MOTIF_CHECK(cond, "fmt {}", args...): throws motif::Error with file:line and the condition.
#define MOTIF_CHECK(cond, ...)                                                          \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      ::motif::detail::throw_check_failure(__FILE__, __LINE__, #cond,                   \
                                           ::fmt::format(__VA_ARGS__));                  \
    }                                                                                   \
  } while (0)
