#include "kernels/fp32_gemm.h"

#include <ATen/ATen.h>
#include <fmt/ranges.h>

#include "common/error.h"
#include "kernels/blas_gemm.h"

namespace motif {
namespace {

// A matrix as gemm_rows takes it: row-major storage of x or of xᵀ.
template <typename T>
struct Operand {
  const T* data;
  int64_t ld;
  bool trans;
  at::Tensor copy;  // keeps a contiguous copy alive when x had neither layout
};

// T: float, or uint16_t for bf16's bits.
template <typename T>
Operand<T> operand(const at::Tensor& x) {
  auto ptr = [](const at::Tensor& t) { return static_cast<const T*>(t.data_ptr()); };
  const int64_t rows = x.size(0), cols = x.size(1);
  if (x.stride(1) == 1 || cols == 1) {  // rows contiguous
    const int64_t ld = rows > 1 ? x.stride(0) : cols;
    if (ld >= cols && ld > 0) return {ptr(x), ld, false, {}};
  }
  if (x.stride(0) == 1 || rows == 1) {  // columns contiguous: xᵀ is row-major
    const int64_t ld = cols > 1 ? x.stride(1) : rows;
    if (ld >= rows && ld > 0) return {ptr(x), ld, true, {}};
  }
  auto c = x.contiguous();
  return {ptr(c), cols, false, c};
}

// fp32 (or already rounded bf16) a times bf16 b (a frozen weight).
bool bf16_weight(const at::Tensor& a, const at::Tensor& b) {
  return (a.scalar_type() == at::kFloat || a.scalar_type() == at::kBFloat16) && b.scalar_type() == at::kBFloat16;
}

bool on_gemm_rows(const at::Tensor& a, const at::Tensor& b) {
  return onednn_sgemm() && a.scalar_type() == at::kFloat && b.scalar_type() == at::kFloat && a.size(1) > 0;
}

// The output's row stride for the GEMM; its rows must be contiguous.
int64_t output_ld(const at::Tensor& out) {
  MOTIF_CHECK(out.stride(1) == 1 || out.size(1) == 1, "fp32_mm_out: out needs contiguous rows (strides [{}])",
              fmt::join(out.strides(), ", "));
  return out.size(0) > 1 ? out.stride(0) : out.size(1);
}

void check_2d(const at::Tensor& a, const at::Tensor& b) {
  MOTIF_CHECK(a.dim() == 2 && b.dim() == 2 && a.size(1) == b.size(0), "fp32_mm: cannot multiply [{}] by [{}]",
              fmt::join(a.sizes(), ", "), fmt::join(b.sizes(), ", "));
}

}  // namespace

at::Tensor fp32_mm(const at::Tensor& a, const at::Tensor& b, float alpha) {
  check_2d(a, b);
  if (!bf16_weight(a, b) && !on_gemm_rows(a, b)) return alpha == 1.0f ? at::mm(a, b) : at::mm(a, b).mul_(alpha);
  auto out = at::empty({a.size(0), b.size(1)}, a.options().dtype(at::kFloat));
  fp32_mm_out(out, a, b, alpha, 0.0f);
  return out;
}

void fp32_mm_out(const at::Tensor& out, const at::Tensor& a, const at::Tensor& b, float alpha, float beta) {
  check_2d(a, b);
  MOTIF_CHECK(out.dim() == 2 && out.size(0) == a.size(0) && out.size(1) == b.size(1), "fp32_mm_out: out [{}] for [{}]·[{}]",
              fmt::join(out.sizes(), ", "), fmt::join(a.sizes(), ", "), fmt::join(b.sizes(), ", "));
  if (bf16_weight(a, b) && out.scalar_type() == at::kFloat) {
    const auto a16 = a.to(at::kBFloat16);  // keeps a's layout (rows or columns contiguous); a itself if bf16
    if (bf16_gemm_kernel() && !native_bf16_gemm()) {
      // No bf16 GEMM on this CPU: the same bf16 values multiplied on the fp32 GEMM (layouts kept).
      fp32_mm_out(out, a16.to(at::kFloat), b.to(at::kFloat), alpha, beta);
      return;
    }
    if (!bf16_gemm_kernel() || out.size(0) == 0 || out.size(1) == 0 || a.size(1) == 0) {
      const auto product = at::mm(a16, b).to(at::kFloat);  // ATen's bf16 matmul (a bf16 result)
      auto o = out;
      if (beta == 0.0f) {
        o.copy_(product).mul_(alpha);
      } else {
        o.mul_(beta).add_(product, alpha);
      }
      return;
    }
    const auto A = operand<uint16_t>(a16), B = operand<uint16_t>(b);
    bf16_gemm_rows(A.trans, B.trans, a.size(0), b.size(1), a.size(1), alpha, A.data, A.ld, B.data, B.ld, beta,
                   out.data_ptr<float>(), output_ld(out));
    return;
  }
  if (!on_gemm_rows(a, b) || out.scalar_type() != at::kFloat) {
    auto o = out;  // addmm_ writes through the view
    o.addmm_(a, b, beta, alpha);
    return;
  }
  const auto A = operand<float>(a), B = operand<float>(b);
  gemm_rows(A.trans, B.trans, a.size(0), b.size(1), a.size(1), alpha, A.data, A.ld, B.data, B.ld, beta,
            out.data_ptr<float>(), output_ld(out));
}

}  // namespace motif
