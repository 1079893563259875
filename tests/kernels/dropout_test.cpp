// kernels/dropout: the counter-based mask — its rate, the scale of kept values, that it is a
// function of (key, index) alone (every instruction-set path, any chunking, any thread count), that
// neighbouring elements and neighbouring keys are independent, that backward regenerates the
// forward's mask, and that seeding ATen's generator reproduces the keys.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <cmath>

#include "kernels/dropout.h"
#include "kernels/vector_math.h"

namespace motif::kernels {
namespace {

constexpr DropoutKey kKey{0x12345678u, 0x9abcdef0u};

template <typename F>
void on_every_path(F&& f) {
  for (const auto isa : {vec::Isa::avx512, vec::Isa::avx2, vec::Isa::plain}) {
    if (static_cast<int>(isa) > static_cast<int>(vec::cpu_isa())) continue;
    vec::ScopedIsaCap cap(isa);
    f(vec::isa_name(isa));
  }
}

// The kept fraction of n elements stays within 5 standard deviations of 1 − p.
void expect_rate(const at::Tensor& kept, double p, const std::string& what) {
  const double n = static_cast<double>(kept.numel());
  const double rate = kept.to(at::kDouble).sum().item<double>() / n;
  EXPECT_NEAR(rate, 1.0 - p, 5.0 * std::sqrt(p * (1.0 - p) / n)) << what;
}

TEST(CounterDropout, KeepsOneMinusPAndScalesWhatItKeeps) {
  for (const double p : {0.05, 0.3, 0.5, 0.9}) {
    const auto x = at::ones({1 << 20});
    const auto y = counter_dropout(x, p, kKey);
    const float scale = 1.0f / static_cast<float>(1.0 - p);
    const auto kept = y != 0;
    EXPECT_TRUE(torch::equal(y.masked_select(kept), at::full({kept.sum().item<int64_t>()}, scale)))
        << "p " << p << ": kept values are x / (1 − p)";
    expect_rate(kept, p, "p " + std::to_string(p));
  }
  EXPECT_TRUE(torch::equal(counter_dropout(at::ones({100}), 0.0, kKey), at::ones({100})));
  EXPECT_THROW(counter_dropout(at::ones({4}), 1.0, kKey), std::exception);
  EXPECT_THROW(counter_dropout(at::ones({4}), -0.1, kKey), std::exception);
}

TEST(CounterDropout, TheMaskIsAFunctionOfKeyAndIndexAlone) {
  const int64_t n = 1000003;  // not a multiple of any vector width
  const auto x = at::randn({n});
  at::Tensor reference;
  {
    vec::ScopedIsaCap cap(vec::Isa::plain);
    reference = at::empty({n});
    dropout_span(x.data_ptr<float>(), reference.data_ptr<float>(), n, 0, kKey, 0.25);
  }
  on_every_path([&](const char* path) {
    EXPECT_TRUE(torch::equal(counter_dropout(x, 0.25, kKey), reference)) << path;
    // Any chunking: the spans [0, k) and [k, n) at their offsets give the same elements.
    for (const int64_t k : {1, 15, 16, 17, 500001}) {
      auto pieces = at::empty({n});
      dropout_span(x.data_ptr<float>(), pieces.data_ptr<float>(), k, 0, kKey, 0.25);
      dropout_span(x.data_ptr<float>() + k, pieces.data_ptr<float>() + k, n - k, static_cast<uint32_t>(k), kKey, 0.25);
      EXPECT_TRUE(torch::equal(pieces, reference)) << path << " split at " << k;
    }
  });
  const int threads = at::get_num_threads();
  for (const int t : {1, 2}) {
    at::set_num_threads(t);
    EXPECT_TRUE(torch::equal(counter_dropout(x, 0.25, kKey), reference)) << t << " threads";
  }
  at::set_num_threads(threads);
  // Shape does not enter: a [1000, 1000] tensor is masked as its flattened 10⁶ elements.
  const auto square = at::randn({1000, 1000});
  EXPECT_TRUE(torch::equal(counter_dropout(square, 0.25, kKey).flatten(), counter_dropout(square.flatten(), 0.25, kKey)));
  EXPECT_FALSE(torch::equal(counter_dropout(x, 0.25, DropoutKey{kKey.lo + 1, kKey.hi}), reference));
  EXPECT_FALSE(torch::equal(counter_dropout(x, 0.25, DropoutKey{kKey.lo, kKey.hi + 1}), reference));
}

TEST(CounterDropout, NeighbouringElementsAndNeighbouringKeysAreIndependent) {
  const double p = 0.5;
  const int64_t n = 1 << 21;
  const auto ones = at::ones({n});
  const auto a = counter_dropout(ones, p, kKey) != 0;
  // Adjacent elements: both kept with probability (1 − p)²; every pair (i, i + 1) checked.
  expect_rate(a.slice(0, 0, n - 1).logical_and(a.slice(0, 1, n)), 1.0 - (1.0 - p) * (1.0 - p), "pairs (i, i+1)");
  // Elements 16 apart (one AVX-512 vector): no lane pattern repeats.
  expect_rate(a.slice(0, 0, n - 16).logical_and(a.slice(0, 16, n)), 1.0 - (1.0 - p) * (1.0 - p), "pairs (i, i+16)");
  // Keys one apart in either half (as consecutive draws might be): masks agree on half the elements.
  for (const auto other : {DropoutKey{kKey.lo + 1, kKey.hi}, DropoutKey{kKey.lo, kKey.hi + 1}}) {
    const auto b = counter_dropout(ones, p, other) != 0;
    expect_rate(a.logical_and(b), 1.0 - (1.0 - p) * (1.0 - p), "two keys");
  }
}

TEST(CounterDropout, BackwardRegeneratesTheForwardsMask) {
  const auto x = at::randn({37, 129}).requires_grad_(true);
  const double p = 0.4;
  const auto y = counter_dropout(x, p, kKey);
  const auto g = at::randn({37, 129});
  y.backward(g);
  const float scale = 1.0f / static_cast<float>(1.0 - p);
  const auto kept = (y != 0).to(at::kFloat);
  EXPECT_TRUE(torch::equal(x.grad(), g * kept * scale));
  expect_rate(kept.to(at::kBool), p, "the mask used");
}

TEST(CounterDropout, SeedingAtensGeneratorReproducesTheKeys) {
  at::manual_seed(7);
  const auto a = draw_dropout_key(), b = draw_dropout_key();
  at::manual_seed(7);
  const auto c = draw_dropout_key();
  EXPECT_EQ(a.lo, c.lo);
  EXPECT_EQ(a.hi, c.hi);
  EXPECT_FALSE(a.lo == b.lo && a.hi == b.hi);
}

TEST(CounterDropout, OtherDtypesAreCastToFp32First) {
  const auto x = at::randn({1000}).to(at::kBFloat16);
  const auto y = counter_dropout(x, 0.2, kKey);
  EXPECT_EQ(y.scalar_type(), at::kFloat);
  EXPECT_TRUE(torch::equal(y, counter_dropout(x.to(at::kFloat), 0.2, kKey)));
}

}  // namespace
}  // namespace motif::kernels
