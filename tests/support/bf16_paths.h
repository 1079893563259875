// The two ways train.bf16's products run (kernels/fp32_gemm.h), for tests that must hold on both:
// oneDNN's bf16 GEMM where this CPU runs it (AVX-512), and both bf16 operands widened to fp32 on
// the fp32 GEMM (any CPU). Either way a product equals the fp32 product of the bf16-rounded operands.
#pragma once

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "kernels/blas_gemm.h"
#include "kernels/fused_or_reference.h"

namespace motif::test {

// x rounded to bf16 (round to nearest even) and widened back: what the bf16 GEMM multiplies.
inline at::Tensor rounded_to_bf16(const at::Tensor& x) { return x.to(at::kBFloat16).to(at::kFloat); }

// Runs f on oneDNN's bf16 GEMM (when this CPU runs it), then on the widened fp32 path.
template <typename F>
void on_each_bf16_path(F&& f) {
  ScopedKernels fused_set(KernelSet::all_fused());
  ASSERT_TRUE(bf16_gemm_kernel());
  if (native_bf16_gemm()) {
    SCOPED_TRACE("native oneDNN bf16 GEMM");
    f();
  }
  ScopedWidenedBf16Gemm widened;
  ASSERT_FALSE(native_bf16_gemm());
  SCOPED_TRACE("widened to fp32");
  f();
}

}  // namespace motif::test
