// kernels/vector_math (AVX-512, AVX2 and plain loops, each where the CPU has it) against double-precision and ATen references, the
// MLP's fused silu(gate)·up, and that at::parallel_for in our own code really uses ATen's threads
// (it is a header template over `#pragma omp parallel`: without -fopenmp it runs serially).
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "common/error.h"
#include "kernels/fused_or_reference.h"
#include "kernels/parallel_rows.h"
#include "kernels/silu_mul.h"
#include "kernels/vector_math.h"
#include "tests/support/test_support.h"

namespace motif::model {
namespace {

using kernels::silu_mul;

// Runs f once on every path this CPU has: AVX-512, AVX2, the plain loops.
template <typename F>
void on_every_path(F&& f) {
  for (const auto isa : {vec::Isa::avx512, vec::Isa::avx2, vec::Isa::plain}) {
    if (static_cast<int>(isa) > static_cast<int>(vec::cpu_isa())) continue;
    vec::ScopedIsaCap cap(isa);
    ASSERT_EQ(vec::isa(), isa);
    f(vec::isa_name(isa));
  }
}

TEST(ParallelFor, SplitsOverAtenThreadsInOurCode) {
  const int previous = at::get_num_threads();
  at::set_num_threads(2);
  std::mutex m;
  std::set<std::thread::id> ids;
  parallel_rows(64, 1, [&](int64_t) {  // what the kernels call
    std::lock_guard<std::mutex> lock(m);
    ids.insert(std::this_thread::get_id());
  });
  at::set_num_threads(previous);
  EXPECT_EQ(ids.size(), 2u) << "at::parallel_for ran on one thread: is the target compiled with OpenMP?";
}

TEST(VectorMath, ExpWithinTwoUlpAndSpecialValues) {
  std::vector<float> x;
  for (float v = -87.0f; v < 88.0f; v += 0.0137f) x.push_back(v);
  for (const float v : {0.0f, -0.0f, 1e-8f, -1e-8f, 0.5f, -0.34657359f, 0.34657359f}) x.push_back(v);
  on_every_path([&](const char* path) {
    std::vector<float> y(x.size());
    vec::exp(x.data(), y.data(), static_cast<int64_t>(x.size()));
    double worst = 0.0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double ref = std::exp(static_cast<double>(x[i]));
      const double ulp = std::ldexp(1.0, std::ilogb(static_cast<float>(ref)) - 23);
      worst = std::max(worst, std::fabs(y[i] - ref) / ulp);
    }
    EXPECT_LE(worst, 2.0) << path;
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> special = {std::numeric_limits<float>::lowest(), -inf, -104.0f, inf, 100.0f,
                                  std::numeric_limits<float>::quiet_NaN()};
    std::vector<float> out(special.size());
    vec::exp(special.data(), out.data(), static_cast<int64_t>(special.size()));
    EXPECT_EQ(out[0], 0.0f) << path << ": masked scores (the dtype's lowest) must give exactly 0";
    EXPECT_EQ(out[1], 0.0f) << path;
    EXPECT_LT(out[2], 1e-44f) << path;
    EXPECT_EQ(out[3], inf) << path;
    EXPECT_EQ(out[4], inf) << path;
    EXPECT_TRUE(std::isnan(out[5])) << path;
  });
}

// Results below FLT_MIN (x in about (-104, -87.3)): 2^n is not a normal float there, so the AVX2
// path scales in two factors and the AVX-512 one by scalef; either way the result rounds once to
// the subnormal grid, within one subnormal step (2^-149) of the exact value.
TEST(VectorMath, ExpRoundsOnceIntoTheSubnormals) {
  std::vector<float> x;
  for (float v = -103.9f; v < -87.4f; v += 0.0173f) x.push_back(v);
  on_every_path([&](const char* path) {
    std::vector<float> y(x.size());
    vec::exp(x.data(), y.data(), static_cast<int64_t>(x.size()));
    double worst = 0.0;
    for (size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::fabs(y[i] - std::exp(static_cast<double>(x[i]))));
    EXPECT_LE(worst, std::ldexp(1.0, -149)) << path;
  });
}

// Rows of every length around the 8- and 16-lane blocks, with and without the two biases.
TEST(VectorMath, SoftmaxRowEqualsAtenSoftmaxOfTheBiasedRow) {
  at::manual_seed(11);
  on_every_path([&](const char* path) {
    for (const int64_t n : {1, 7, 15, 16, 17, 33, 725}) {
      for (const int64_t split : {int64_t{0}, n / 3, n}) {
        const auto x = at::randn({n}) * 4.0;
        auto head = at::randn({std::max<int64_t>(split, 1)});
        auto tail = at::randn({std::max<int64_t>(n - split, 1)});
        tail[0] = std::numeric_limits<float>::lowest();  // a masked key
        auto row = x.clone();
        vec::softmax_row(row.data_ptr<float>(), n, head.data_ptr<float>(), split, tail.data_ptr<float>());
        const auto biased = at::cat({x.narrow(0, 0, split) + head.narrow(0, 0, split),
                                     x.narrow(0, split, n - split) + tail.narrow(0, 0, n - split)});
        const std::string what = fmt::format("{} n={} split={}", path, n, split);
        EXPECT_TRUE(test::all_close(what, row, at::softmax(biased, 0), 3e-7));
        if (split < n && n > 1) {  // (a row of one masked key is all masked: uniform, 1)
          EXPECT_EQ(row[split].item<float>(), 0.0f) << what << ": the masked key";
        }
        auto plain = x.clone();
        vec::softmax_row(plain.data_ptr<float>(), n);  // no bias
        EXPECT_TRUE(test::all_close(what + " unbiased", plain, at::softmax(x, 0), 3e-7));
      }
    }
  });
}

TEST(VectorMath, SoftmaxBackwardRowEqualsAtenSoftmaxBackward) {
  at::manual_seed(13);
  on_every_path([&](const char* path) {
    for (const int64_t n : {1, 15, 16, 17, 725}) {
      const auto p = at::softmax(at::randn({3, n}) * 3.0, -1);
      const auto dp = at::randn({3, n});
      auto ds = dp.clone();
      for (int64_t r = 0; r < 3; ++r) vec::softmax_backward_row(p[r].data_ptr<float>(), ds[r].data_ptr<float>(), n);
      EXPECT_TRUE(test::all_close(fmt::format("{} n={}", path, n), ds, at::_softmax_backward_data(dp, p, -1, at::kFloat),
                                  1e-6));
    }
  });
}

// gate and up as the column blocks of one [N, 2F] product, as the MLP gets them.
TEST(SiluMul, EqualsSiluTimesUpForwardAndBackward) {
  at::manual_seed(12);
  const int64_t rows = 37, width = 45;
  auto gate_up = (at::randn({rows, 2 * width}) * 3.0).requires_grad_(true);
  const auto upstream = at::randn({rows, width});
  auto ref_in = gate_up.detach().clone().requires_grad_(true);
  const auto ref = at::silu(ref_in.narrow(1, 0, width)) * ref_in.narrow(1, width, width);
  const auto ref_grad = torch::autograd::grad({ref}, {ref_in}, {upstream})[0];
  on_every_path([&](const char* path) {
    const auto parts = gate_up.split(width, 1);
    const auto h = silu_mul(parts[0], parts[1]);
    ASSERT_NE(h.grad_fn(), nullptr);
    EXPECT_THAT(h.grad_fn()->name(), ::testing::HasSubstr("SiluMulFunction"));
    EXPECT_TRUE(test::all_close(std::string(path) + " h", h, ref, 2e-6));
    const auto grad = torch::autograd::grad({h}, {gate_up}, {upstream})[0];
    EXPECT_TRUE(test::all_close(std::string(path) + " d(gate, up)", grad, ref_grad, 4e-6));
  });
  // 3-D input, the reference kernel set and bf16 take ATen's composition.
  const auto g3 = at::randn({2, 5, width}), u3 = at::randn({2, 5, width});
  EXPECT_TRUE(test::all_close("3-D", silu_mul(g3, u3), at::silu(g3) * u3, 2e-6));
  {
    ScopedKernels reference(KernelSet::without(Kernel::silu_mul));
    EXPECT_TRUE(torch::equal(silu_mul(g3, u3), at::silu(g3) * u3));
  }
  const auto gb = g3.to(at::kBFloat16), ub = u3.to(at::kBFloat16);
  EXPECT_TRUE(torch::equal(silu_mul(gb, ub), at::silu(gb) * ub));
  EXPECT_THROW(silu_mul(g3, u3.narrow(2, 0, 4)), motif::Error);
}

}  // namespace
}  // namespace motif::model
