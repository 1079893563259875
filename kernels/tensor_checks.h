// Shape checks with readable messages, for kernels and modules alike.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <vector>

namespace motif {

// "[2, 50, 1024]"
std::string shape_str(at::IntArrayRef shape);

// "expected [*, 577, 1024], got [2, 50, 1024]" (-1 = any) as a motif::Error naming `what`.
void check_shape(const at::Tensor& t, const std::vector<int64_t>& expected, const std::string& what);

}  // namespace motif
