// Batch-invariant products (kernels/batch_invariant.h): a row multiplied among any other rows, at
// any position, on any thread count, gives the same bits — and the tuned GEMMs alone do not,
// which is why the mode exists. Shapes: hf-tiny's linears and LLaVA-7B's widths (on a few rows),
// fp32 and bf16 weights, a transposed or row-major weight, alpha and beta.
#include <gmock/gmock.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include "kernels/batch_invariant.h"
#include "kernels/blas_gemm.h"
#include "kernels/fp32_gemm.h"
#include "kernels/fused_or_reference.h"
#include "tests/support/test_support.h"

namespace motif {
namespace {

struct Shape {
  int64_t n, k;
  bool bf16;
};

// x [m, k] · Wᵀ (W [n, k], a Linear's weight), through fp32_mm_out with beta on a copy of `c`.
at::Tensor product(const at::Tensor& x, const at::Tensor& w, const at::Tensor& c, float alpha, float beta) {
  auto out = c.clone();
  fp32_mm_out(out, x, w.t(), alpha, beta);
  return out;
}

// ATen's (and oneDNN's) thread count for a scope.
class AtenThreads {
 public:
  explicit AtenThreads(int n) : previous_(at::get_num_threads()) { at::set_num_threads(n); }
  ~AtenThreads() { at::set_num_threads(previous_); }

 private:
  int previous_;
};

// Rows [first, first + count) of x multiplied alone equal the same rows of the whole product.
bool rows_equal(const at::Tensor& whole, const at::Tensor& part, int64_t first) {
  return torch::equal(whole.narrow(0, first, part.size(0)), part);
}

class BatchInvariant : public ::testing::TestWithParam<Shape> {};

TEST_P(BatchInvariant, ARowGetsTheSameBitsWhateverRowsShareItsProduct) {
  ScopedKernels fused_set(KernelSet::all_fused());
  const auto [n, k, bf16] = GetParam();
  at::manual_seed(5);
  const int64_t m = 2 * kInvariantRowTile + 37;
  const auto x = at::randn({m, k});
  auto w = at::randn({n, k}) * 0.05;
  if (bf16) w = w.to(at::kBFloat16);
  const auto c = at::randn({m, n});
  ScopedBatchInvariantProducts on;
  AtenThreads two(2);
  for (const auto& [alpha, beta] : {std::pair{1.0f, 0.0f}, std::pair{0.5f, 1.0f}}) {
    SCOPED_TRACE(::testing::Message() << "alpha " << alpha << " beta " << beta);
    const auto whole = product(x, w, c, alpha, beta);
    // One row, a few rows, a tile's worth at an odd offset, and everything but the first row.
    for (const auto& [first, count] : {std::pair<int64_t, int64_t>{0, 1}, {5, 3}, {17, kInvariantRowTile},
                                       {m - 1, 1}, {1, m - 1}, {40, 90}}) {
      const auto part = product(x.narrow(0, first, count), w, c.narrow(0, first, count), alpha, beta);
      EXPECT_TRUE(rows_equal(whole, part, first)) << "rows " << first << "+" << count;
    }
    // A row among different neighbours: the same values in the rows it shares.
    auto other = x.clone();
    other.narrow(0, 0, 50).normal_();
    EXPECT_TRUE(torch::equal(product(other, w, c, alpha, beta).narrow(0, 50, m - 50), whole.narrow(0, 50, m - 50)));
    // And on one thread instead of two.
    {
      AtenThreads single(1);
      EXPECT_TRUE(torch::equal(product(x, w, c, alpha, beta), whole)) << "1 vs 2 threads";
    }
    // The tiles compute the product itself: within float rounding of the untiled one.
    ScopedBatchInvariantProducts off(false);
    EXPECT_TRUE(test::rel_close("tiled vs untiled", whole, product(x, w, c, alpha, beta), 1e-5));
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, BatchInvariant,
                         ::testing::Values(Shape{64, 64, false}, Shape{128, 64, false}, Shape{64, 128, false},
                                           Shape{4096, 1024, false}, Shape{128, 4096, false},
                                           Shape{1024, 4096, true}, Shape{64, 64, true}),
                         [](const auto& info) {
                           return fmt::format("n{}_k{}_{}", info.param.n, info.param.k, info.param.bf16 ? "bf16" : "fp32");
                         });

// Why the mode: without it, the same rows multiplied alone and inside a larger product differ in
// their last bits for some row count (oneDNN picks its kernel by the row count).
TEST(BatchInvariant, WithoutTheModeTheRowCountChangesTheBits) {
  ScopedKernels fused_set(KernelSet::all_fused());
  if (!onednn_sgemm()) GTEST_SKIP() << "oneDNN's sgemm is not loaded";
  at::manual_seed(6);
  const auto x = at::randn({700, 1024});
  const auto w = at::randn({1024, 1024}) * 0.05;
  const auto c = at::zeros({700, 1024});
  AtenThreads two(2);
  const auto whole = product(x, w, c, 1.0f, 0.0f);
  int differing = 0;
  for (const int64_t rows : {1, 4, 16, 100, 300, 600}) {
    differing += !rows_equal(whole, product(x.narrow(0, 0, rows), w, c.narrow(0, 0, rows), 1.0f, 0.0f), 0);
  }
  EXPECT_GT(differing, 0) << "oneDNN gave every row count the same bits: the mode would cost for nothing";
}

}  // namespace
}  // namespace motif
