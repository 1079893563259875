#include "kernels/tensor_checks.h"

#include <fmt/format.h>

#include "common/error.h"

namespace motif {

std::string shape_str(at::IntArrayRef shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void check_shape(const at::Tensor& t, const std::vector<int64_t>& expected, const std::string& what) {
  bool ok = t.dim() == static_cast<int64_t>(expected.size());
  for (size_t i = 0; ok && i < expected.size(); ++i) ok = expected[i] < 0 || t.size(i) == expected[i];
  if (ok) return;
  std::string e = "[";
  for (size_t i = 0; i < expected.size(); ++i) {
    e += (i ? ", " : "") + (expected[i] < 0 ? std::string("*") : std::to_string(expected[i]));
  }
  throw Error(fmt::format("{}: expected {}], got {}", what, e, shape_str(t.sizes())));
}

}  // namespace motif
