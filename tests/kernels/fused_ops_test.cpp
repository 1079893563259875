// The fused kernels against the reference ATen formulas they replace, bit for bit (forward and
// backward): rope_rows vs apply_rope(...)·scale; LoRA's in-place add vs base + scaling·B(A(x)).
// gemm_rows (raw BLAS on strided sub-matrices) against at::mm, and causal_attention's row blocks
// against eager attention, to float rounding.
// RMSNorm's kernel sums the mean square in another order, so it is held to float rounding.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <fmt/format.h>

#include "common/error.h"
#include "kernels/blas_gemm.h"
#include "kernels/blas_threads.h"
#include "kernels/fp32_gemm.h"
#include "kernels/fused_or_reference.h"
#include "kernels/gemm_profile.h"
#include "kernels/rms_norm.h"
#include "lora/lora_linear.h"
#include "model/attention.h"
#include "model/linear.h"
#include "model/llama.h"
#include "model/norms.h"
#include "model/rotary.h"
#include "model/shared_input_linears.h"
#include "tests/support/test_support.h"

namespace motif::model {
namespace {

using kernels::rms_norm_reference;

struct RopeCase {
  int64_t batch, seq_len, heads, head_dim;
  double scale;
};

class RopeRows : public ::testing::TestWithParam<RopeCase> {};

TEST_P(RopeRows, EqualsTheReferenceFormulaBitForBit) {
  const auto p = GetParam();
  at::manual_seed(11);
  auto positions = at::arange(p.seq_len, at::kLong).add(3).unsqueeze(0).expand({p.batch, p.seq_len}).contiguous();
  if (p.seq_len > 1) positions[0][0] = 0;  // position 0 (cos 1, sin 0) among the rows
  auto [cos, sin] = rope_cos_sin(positions, p.head_dim, 10000.0);
  // The projection's layout [B, T, H, d], as a view of a wider buffer (not contiguous).
  auto base = at::randn({p.batch, p.seq_len, p.heads, p.head_dim + 4});
  auto x_ref = base.narrow(3, 0, p.head_dim).clone().requires_grad_(true);
  auto x_fused = x_ref.detach().clone().requires_grad_(true);
  auto ref = apply_rope(x_ref.transpose(1, 2), cos, sin).mul(p.scale).transpose(1, 2);
  auto fused = rope_rows(x_fused, cos, sin, p.scale);
  ASSERT_EQ(fused.sizes(), ref.sizes());
  EXPECT_TRUE(torch::equal(fused, ref.contiguous()));
  // Upstream gradient arriving transposed, as the attention's (B, H, T, d) view hands it back.
  auto g = at::randn({p.batch, p.heads, p.seq_len, p.head_dim}).transpose(1, 2);
  ref.backward(g);
  fused.backward(g);
  EXPECT_TRUE(torch::equal(x_fused.grad(), x_ref.grad()));
  // A mistake in either half of rotate_half would show: the rotation is not the identity.
  EXPECT_FALSE(torch::equal(fused, x_fused.detach() * p.scale));
}

INSTANTIATE_TEST_SUITE_P(Shapes, RopeRows,
                         ::testing::Values(RopeCase{2, 7, 4, 16, 0.25}, RopeCase{1, 90, 8, 64, 0.125},
                                           RopeCase{3, 5, 2, 8, 1.0}, RopeCase{1, 1, 4, 64, 1.0 / std::sqrt(48.0)}));

// A Linear in -> out with N(0, weight_std²) weights and LoRA r 8, scaling 2, its B random (so the
// branch counts). trainable_base: also a random bias, and weight and bias require gradients.
std::pair<Linear, std::shared_ptr<lora::LoraDelta>> lora_linear(int64_t in, int64_t out, bool trainable_base,
                                                                 double weight_std) {
  Linear lin(in, out, trainable_base, at::TensorOptions().dtype(at::kFloat));
  {
    at::NoGradGuard no_grad;
    lin->weight.normal_(0.0, weight_std);
    if (trainable_base) lin->bias.normal_();
  }
  lin->weight.requires_grad_(trainable_base);
  if (trainable_base) lin->bias.requires_grad_(true);
  auto delta = std::make_shared<lora::LoraDelta>(*lin, 8, 2.0, 0.0, 3);
  {
    at::NoGradGuard no_grad;
    delta->lora_B().normal_(0.0, 0.1);
  }
  lin->set_delta(delta);
  return {lin, delta};
}

// q, k, v-like Linears on one input as one product: outputs and the gradients of x and of every
// LoRA factor equal each Linear's own forward (with and without LoRA, one output unused so its
// gradient is undefined); a trainable base weight or a bias takes the separate Linears.
TEST(SharedInputLinears, EqualTheSeparateLinearsForwardAndBackward) {
  if (!onednn_sgemm_loaded()) GTEST_SKIP() << "the fused product runs on oneDNN";
  at::manual_seed(12);
  for (const bool with_lora : {true, false}) {
    std::vector<Linear> owners;
    std::vector<LinearImpl*> linears;
    std::vector<at::Tensor> factors;
    for (const int64_t out : {40, 24, 40}) {
      auto [lin, delta] = lora_linear(48, out, /*trainable_base=*/false, 0.5);
      if (!with_lora) lin->set_delta(nullptr);
      if (with_lora) factors.insert(factors.end(), {delta->lora_A(), delta->lora_B()});
      owners.push_back(lin);
      linears.push_back(lin.get());
    }
    auto x = at::randn({3, 33, 48}).requires_grad_(true);
    std::vector<at::Tensor> inputs{x};
    inputs.insert(inputs.end(), factors.begin(), factors.end());
    auto loss_of = [](const std::vector<at::Tensor>& ys, const at::Tensor& g0, const at::Tensor& g2) {
      return (ys[0] * g0).sum() + (ys[2] * g2).sum();  // ys[1] unused: no gradient reaches it
    };
    const auto g0 = at::randn({3, 33, 40}), g2 = at::randn({3, 33, 40});
    const auto fused = shared_input_linears(linears, x);
    ASSERT_EQ(fused.size(), 3u);
    // One product: the outputs are column blocks of one [N, 104] buffer.
    EXPECT_EQ(fused[1].data_ptr<float>(), fused[0].data_ptr<float>() + 40);
    EXPECT_EQ(fused[0].stride(1), 104);
    // Unused tensors (the separate path's unused B) get zeros.
    auto grads_of = [&](const at::Tensor& loss) {
      auto g = torch::autograd::grad({loss}, inputs, {}, c10::nullopt, false, /*allow_unused=*/true);
      for (size_t i = 0; i < g.size(); ++i) {
        if (!g[i].defined()) g[i] = at::zeros_like(inputs[i]);
      }
      return g;
    };
    const auto grads = grads_of(loss_of(fused, g0, g2));
    std::vector<at::Tensor> separate, ref_grads;
    {
      ScopedKernels reference(KernelSet::without(Kernel::shared_input_linears));
      separate = shared_input_linears(linears, x);
      EXPECT_NE(separate[1].data_ptr<float>(), separate[0].data_ptr<float>() + 40);
      ref_grads = grads_of(loss_of(separate, g0, g2));
    }
    const std::string what = with_lora ? "with LoRA" : "without LoRA";
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_TRUE(test::all_close(what + " y" + std::to_string(i), fused[i], separate[i], 1e-5));
    }
    for (size_t i = 0; i < grads.size(); ++i) {
      EXPECT_TRUE(test::all_close(what + " gradient " + std::to_string(i), grads[i], ref_grads[i], 1e-5));
    }
    if (with_lora) {
      // inputs: x, then A, B per linear; the unused output's A and B get zeros, the others do not.
      EXPECT_TRUE(torch::equal(grads[3], at::zeros_like(grads[3])));
      EXPECT_TRUE(torch::equal(grads[4], at::zeros_like(grads[4])));
      for (const size_t i : {1, 2, 5, 6}) EXPECT_GT(grads[i].abs().max().item<double>(), 0.0) << i;
    }
  }
  // The first fused call packed the weights into one buffer (values kept); a weight replaced
  // afterwards (set_data, as a checkpoint load does) is packed again on the next call.
  {
    auto [a, da] = lora_linear(48, 16, false, 0.5);
    auto [b, db] = lora_linear(48, 8, false, 0.5);
    const auto x = at::randn({6, 48});
    const auto wa = a->weight.clone(), wb = b->weight.clone();
    auto expected_b = b->forward(x);
    const auto first = shared_input_linears({a.get(), b.get()}, x);
    EXPECT_EQ(b->weight.data_ptr<float>(), a->weight.data_ptr<float>() + 16 * 48);
    EXPECT_TRUE(torch::equal(a->weight, wa));
    EXPECT_TRUE(torch::equal(b->weight, wb));
    EXPECT_TRUE(test::all_close("packed", first[1], expected_b, 1e-5));
    {
      at::NoGradGuard no_grad;
      b->weight.set_data(at::randn({8, 48}));
    }
    expected_b = b->forward(x);
    const auto again = shared_input_linears({a.get(), b.get()}, x);
    EXPECT_EQ(b->weight.data_ptr<float>(), a->weight.data_ptr<float>() + 16 * 48);
    EXPECT_TRUE(test::all_close("repacked", again[1], expected_b, 1e-5));
  }
  // A trainable base weight takes the separate Linears (its gradient is theirs to compute).
  auto [trainable, unused] = lora_linear(48, 40, /*trainable_base=*/true, 0.5);
  auto [frozen, unused_delta] = lora_linear(48, 40, /*trainable_base=*/false, 0.5);
  const auto x = at::randn({5, 48});
  const auto out = shared_input_linears({frozen.get(), trainable.get()}, x);
  EXPECT_NE(out[1].data_ptr<float>(), out[0].data_ptr<float>() + 40);
  EXPECT_TRUE(test::all_close("trainable base", out[1], trainable->forward(x), 1e-6));
}

// Bit for bit on one GEMM engine: the BLAS at::linear uses (oneDNN rounds its sums differently;
// LoraAdd.OnOneDnnMatchesTheAtenGraph holds that path to float rounding).
TEST(LoraAdd, EqualsBasePlusScaledBranchBitForBit) {
  ScopedKernels blas(KernelSet::without(Kernel::onednn_gemm));
  at::manual_seed(5);
  auto [lin, delta] = lora_linear(48, 40, /*trainable_base=*/false, 1.0);
  auto x = at::randn({3, 33, 48}).requires_grad_(true);
  auto x_ref = x.detach().clone().requires_grad_(true);
  auto fused = lin->forward(x);
  auto ref = at::linear(x_ref, lin->weight) + delta->forward(x_ref);
  EXPECT_TRUE(torch::equal(fused, ref));
  auto g = at::randn(ref.sizes());
  auto grads_fused = torch::autograd::grad({fused}, {x, delta->lora_A(), delta->lora_B()}, {g});
  auto grads_ref = torch::autograd::grad({ref}, {x_ref, delta->lora_A(), delta->lora_B()}, {g});
  for (size_t i = 0; i < grads_ref.size(); ++i) {
    EXPECT_TRUE(torch::equal(grads_fused[i], grads_ref[i])) << "gradient " << i;
  }
}

TEST(RmsNormKernel, MatchesTheReferenceWithinFloatRounding) {
  for (const int64_t d : {16, 512, 36}) {
    at::manual_seed(d);
    RMSNorm norm(d, 1e-6, at::TensorOptions().dtype(at::kFloat));
    {
      at::NoGradGuard no_grad;
      norm->weight.normal_(1.0, 0.3);
    }
    norm->weight.requires_grad_(true);
    auto x = (at::randn({2, 45, d}) * 3.0).requires_grad_(true);
    auto x_ref = x.detach().clone().requires_grad_(true);
    auto w_ref = norm->weight.detach().clone().requires_grad_(true);
    auto y = norm->forward(x);
    auto y_ref = rms_norm_reference(x_ref, w_ref, 1e-6);
    EXPECT_TRUE(test::all_close("rmsnorm y d=" + std::to_string(d), y, y_ref, 2e-6));
    auto g = at::randn(y.sizes());
    auto grads = torch::autograd::grad({y}, {x, norm->weight}, {g});
    auto grads_ref = torch::autograd::grad({y_ref}, {x_ref, w_ref}, {g});
    EXPECT_TRUE(test::all_close("rmsnorm dx d=" + std::to_string(d), grads[0], grads_ref[0], 2e-6));
    EXPECT_TRUE(test::rel_close("rmsnorm dw d=" + std::to_string(d), grads[1], grads_ref[1], 1e-5));
    // Not the identity and not a plain scaling: the mean square and weight both matter.
    EXPECT_GT((y - x).abs().max().item<double>(), 0.1);
  }
}

// Rows run in parallel and dW sums fixed chunks of 128 rows: the same bits on one thread and on
// two, over several chunks and a partial last one.
TEST(RmsNormKernel, SameBitsOnAnyThreadCount) {
  at::manual_seed(9);
  RMSNorm norm(64, 1e-6, at::TensorOptions().dtype(at::kFloat));
  {
    at::NoGradGuard no_grad;
    norm->weight.normal_(1.0, 0.3);
  }
  norm->weight.requires_grad_(true);
  const auto x0 = at::randn({3, 301, 64});
  const auto g = at::randn({3, 301, 64});
  auto run = [&](int threads) {
    const int previous = at::get_num_threads();
    at::set_num_threads(threads);
    auto x = x0.clone().requires_grad_(true);
    auto y = norm->forward(x);
    auto grads = torch::autograd::grad({y}, {x, norm->weight}, {g});
    at::set_num_threads(previous);
    return std::vector<at::Tensor>{y.detach(), grads[0], grads[1]};
  };
  const auto one = run(1), two = run(2);
  for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(torch::equal(one[i], two[i])) << "output " << i;
  auto x_ref = x0.clone().requires_grad_(true);
  auto w_ref = norm->weight.detach().clone().requires_grad_(true);
  auto y_ref = rms_norm_reference(x_ref, w_ref, 1e-6);
  const auto ref = torch::autograd::grad({y_ref}, {x_ref, w_ref}, {g});
  EXPECT_TRUE(test::rel_close("rmsnorm dw, 903 rows", two[2], ref[1], 1e-5));
}

TEST(RmsNormKernel, Bf16TakesTheReferenceFormula) {
  RMSNorm norm(32, 1e-6, at::TensorOptions().dtype(at::kBFloat16));
  {
    at::NoGradGuard no_grad;
    norm->weight.normal_(1.0, 0.3);
  }
  auto x = at::randn({5, 32}).to(at::kBFloat16);
  EXPECT_TRUE(torch::equal(norm->forward(x), rms_norm_reference(x, norm->weight, 1e-6)));
}

// On both engines: oneDNN's row-major dnnl_sgemm and the BLAS's column-major sgemm_.
class GemmRows : public ::testing::TestWithParam<bool> {};

TEST_P(GemmRows, EveryTransposeOnStridedBlocksMatchesMm) {
  const bool onednn = GetParam();
  if (onednn && !onednn_sgemm_loaded()) GTEST_SKIP() << "dnnl_sgemm is not loaded in this process";
  ScopedKernels engine(onednn ? KernelSet::all_fused() : KernelSet::without(Kernel::onednn_gemm));
  ASSERT_EQ(onednn_sgemm(), onednn);
  at::manual_seed(5);
  const int64_t m = 7, n = 5, k = 9;
  for (const bool ta : {false, true}) {
    for (const bool tb : {false, true}) {
      for (const float beta : {0.0f, 1.0f}) {
        // Each operand a block of a wider buffer (row stride > columns), as the attention blocks are.
        auto a_buf = at::randn({ta ? k : m, (ta ? m : k) + 3}), b_buf = at::randn({tb ? n : k, (tb ? k : n) + 2});
        auto a = a_buf.narrow(1, 1, ta ? m : k), b = b_buf.narrow(1, 2, tb ? k : n);
        auto c_buf = at::randn({m, n + 4});
        auto c = c_buf.narrow(1, 3, n);
        const auto expected = (ta ? a.t() : a).mm(tb ? b.t() : b).mul(0.5) + c * beta;
        const auto untouched = c_buf.narrow(1, 0, 3).clone();
        gemm_rows(ta, tb, m, n, k, 0.5f, a.data_ptr<float>(), a.stride(0), b.data_ptr<float>(), b.stride(0), beta,
                  c.data_ptr<float>(), c.stride(0));
        const std::string what = fmt::format("gemm ta={} tb={} beta={}", ta, tb, beta);
        EXPECT_TRUE(test::all_close(what, c, expected, 1e-5));
        EXPECT_TRUE(torch::equal(c_buf.narrow(1, 0, 3), untouched)) << what << ": wrote outside its block";
      }
    }
  }
  float x = 0;
  EXPECT_THROW(gemm_rows(false, false, 2, 2, 2, 1.0f, &x, 1, &x, 2, 0.0f, &x, 2), Error);  // lda 1 < k 2
}

INSTANTIATE_TEST_SUITE_P(Engine, GemmRows, ::testing::Values(true, false),
                         [](const auto& engine) { return engine.param ? "OneDnn" : "Blas"; });

// The bench's GEMM table: every gemm_rows call while recording lands in its shape's row, nothing
// when not recording, and clear() empties it.
TEST(GemmProfile, RecordsEachShapeOnlyWhileRecording) {
  gemm_profile::clear();
  auto a = at::randn({6, 4}), b = at::randn({4, 3}), c = at::empty({6, 3});
  auto gemm = [&](int64_t m) {
    gemm_rows(false, false, m, 3, 4, 1.0f, a.data_ptr<float>(), 4, b.data_ptr<float>(), 3, 0.0f, c.data_ptr<float>(), 3);
  };
  gemm(6);  // not recording
  gemm_profile::start();
  EXPECT_TRUE(gemm_profile::recording());
  gemm(6), gemm(6), gemm(2);
  gemm_profile::stop();
  gemm(2);  // not recording
  gemm_profile::start();
  gemm(6);  // rows accumulate over start/stop pairs
  gemm_profile::stop();
  EXPECT_FALSE(gemm_profile::recording());
  const auto rows = gemm_profile::shapes();
  ASSERT_EQ(rows.size(), 2u);
  const auto& six = rows[0].m == 6 ? rows[0] : rows[1];
  const auto& two = rows[0].m == 6 ? rows[1] : rows[0];
  EXPECT_EQ(six.calls, 3);
  EXPECT_EQ(two.calls, 1);
  EXPECT_EQ(six.n, 3);
  EXPECT_EQ(six.k, 4);
  EXPECT_EQ(six.onednn, onednn_sgemm());
  EXPECT_GT(six.seconds, 0.0);
  EXPECT_GE(rows[0].seconds, rows[1].seconds);  // most time first
  const auto table = gemm_profile::table(1);
  EXPECT_NE(table.find("| [6, 4]·[4, 3] |"), std::string::npos) << table;
  EXPECT_NE(table.find("(all 2 shapes)"), std::string::npos) << table;
  gemm_profile::clear();
  EXPECT_TRUE(gemm_profile::shapes().empty());
}

// The fp32 products on oneDNN (Linear with bias, LoRA's branch) against the plain ATen graph on
// the BLAS, forward and backward, to float rounding.
TEST(LoraAdd, OnOneDnnMatchesTheAtenGraph) {
  if (!onednn_sgemm_loaded()) GTEST_SKIP() << "dnnl_sgemm is not loaded in this process";
  at::manual_seed(8);
  // With a trainable base and bias: dW and db too (the projector's and an unfrozen LLM's case).
  auto [lin, delta] = lora_linear(96, 80, /*trainable_base=*/true, 0.1);
  auto x = at::randn({3, 70, 96}).requires_grad_(true);
  auto x_ref = x.detach().clone().requires_grad_(true);
  ASSERT_TRUE(onednn_sgemm());
  auto y = lin->forward(x);
  ASSERT_FALSE(y.grad_fn()->next_edges().empty());  // y is a view of the 2-D product
  EXPECT_THAT(y.grad_fn()->next_edges()[0].function->name(), ::testing::HasSubstr("LoraAddFunction"));
  at::Tensor ref;
  {
    ScopedKernels aten(KernelSet::all_reference());
    ref = at::linear(x_ref, lin->weight, lin->bias) + delta->forward(x_ref);
  }
  EXPECT_TRUE(test::all_close("linear+lora y", y, ref, 1e-5));
  auto g = at::randn(ref.sizes());
  const std::vector<at::Tensor> wrt = {lin->weight, lin->bias, delta->lora_A(), delta->lora_B()};
  auto inputs = wrt, inputs_ref = wrt;
  inputs.insert(inputs.begin(), x);
  inputs_ref.insert(inputs_ref.begin(), x_ref);
  const auto grads = torch::autograd::grad({y}, inputs, {g});
  std::vector<at::Tensor> grads_ref;
  {
    ScopedKernels aten(KernelSet::all_reference());
    grads_ref = torch::autograd::grad({ref}, inputs_ref, {g});
  }
  const char* names[] = {"dx", "dW", "db", "dA", "dB"};
  for (size_t i = 0; i < grads.size(); ++i) EXPECT_TRUE(test::rel_close(names[i], grads[i], grads_ref[i], 1e-5));
  // Not trivially equal: oneDNN's sums round differently from the BLAS's somewhere.
  EXPECT_FALSE(torch::equal(y, ref) && torch::equal(grads[0], grads_ref[0]) && torch::equal(grads[2], grads_ref[2]));
}

TEST(Fp32Gemm, StridedOperandsAndOutputBlocksMatchMm) {
  at::manual_seed(9);
  auto a = at::randn({40, 30}), b = at::randn({50, 30}).t();  // b: a transposed view
  auto wide = at::randn({40, 60});
  auto out = wide.narrow(1, 5, 50);                            // a block of a wider matrix
  const auto before = wide.clone();
  fp32_mm_out(out, a, b, 0.5f, 1.0f);
  EXPECT_TRUE(test::all_close("block", out, before.narrow(1, 5, 50) + a.mm(b) * 0.5, 1e-5));
  EXPECT_TRUE(torch::equal(wide.narrow(1, 0, 5), before.narrow(1, 0, 5)));
  auto odd = at::randn({30, 8, 40}).select(1, 2).t();          // neither rows nor columns contiguous
  EXPECT_TRUE(test::all_close("copied operand", fp32_mm(odd, at::eye(30)), odd, 1e-6));
  EXPECT_THROW(fp32_mm(a, a), Error);                          // [40, 30]·[40, 30]
}

// Right padding (every row sees key 0) and left padding (the first rows see no key at all: their
// outputs are meaningless in both, so they get no upstream gradient and are not compared).
class CausalBlocks : public ::testing::TestWithParam<bool> {};

TEST_P(CausalBlocks, EqualEagerAttentionForwardAndBackward) {
  const bool left_padding = GetParam();
  at::manual_seed(3);
  const int64_t batch = 2, heads = 4, kv_heads = 2, t = 301, d = 16, pad = 23;
  auto attention_mask = at::ones({batch, t}, at::kLong);
  if (left_padding) attention_mask[1].narrow(0, 0, pad).zero_();
  else attention_mask[1].narrow(0, t - pad, pad).zero_();
  const auto mask = causal_mask(attention_mask, 0, at::kFloat);  // (B, 1, T, T)
  // The projections' (B, T, H, d) layout seen as (B, H, T, d), as the attention gets it.
  auto q = at::randn({batch, t, heads, d}).requires_grad_(true);
  auto k = at::randn({batch, t, kv_heads, d}).requires_grad_(true);
  auto v = at::randn({batch, t, kv_heads, d}).requires_grad_(true);
  auto upstream = at::randn({batch, t, heads * d});
  auto valid_rows = at::ones({batch, t, 1});
  if (left_padding) valid_rows[1].narrow(0, 0, pad).zero_();
  upstream.mul_(valid_rows);
  const auto ref = eager_attention(q.transpose(1, 2), k.transpose(1, 2), v.transpose(1, 2), mask);
  const auto ref_grads = torch::autograd::grad({ref}, {q, k, v}, {upstream});
  // oneDNN (2-thread GEMMs in order) and the BLAS, whose kv heads' GEMMs run side by side, one
  // thread each (parallel_gemms); the mask and softmax fused or as ATen's add_ and _softmax.
  for (const auto& engine : {KernelSet::all_fused(), KernelSet::without(Kernel::onednn_gemm),
                             KernelSet::without(Kernel::softmax)}) {
    ScopedKernels scoped(engine);
    for (const int64_t blocks : {2, 3, 7}) {
      const auto out = causal_attention(q.transpose(1, 2), k.transpose(1, 2), v.transpose(1, 2), mask, blocks);
      ASSERT_NE(out.grad_fn(), nullptr);
      EXPECT_THAT(out.grad_fn()->name(), ::testing::HasSubstr("BlockAttentionFunction"));
      const std::string what = fmt::format("blocks {} {} padding, {}", blocks, left_padding ? "left" : "right",
                                           engine.label());
      EXPECT_TRUE(test::all_close(what + " out", out * valid_rows, ref * valid_rows, 1e-5));
      const auto grads = torch::autograd::grad({out}, {q, k, v}, {upstream});
      EXPECT_TRUE(test::all_close(what + " dq", grads[0], ref_grads[0], 2e-5));
      EXPECT_TRUE(test::all_close(what + " dk", grads[1], ref_grads[1], 2e-5));
      EXPECT_TRUE(test::all_close(what + " dv", grads[2], ref_grads[2], 2e-5));
    }
  }
  EXPECT_EQ(causal_blocks(100), 1);
  EXPECT_EQ(causal_blocks(635), 4);
  EXPECT_EQ(causal_blocks(5000), 8);
}

INSTANTIATE_TEST_SUITE_P(Padding, CausalBlocks, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "Left" : "Right"; });

// CLIP's bidirectional attention (no mask) on the block kernel: equal to eager attention forward
// and backward, grouped-query heads too; the reference kernel set takes eager attention itself.
TEST(FullAttention, EqualsEagerAttentionForwardAndBackward) {
  at::manual_seed(4);
  const int64_t batch = 2, heads = 4, kv_heads = 2, t = 77, d = 16;
  auto q = at::randn({batch, heads, t, d}).requires_grad_(true);
  auto k = at::randn({batch, kv_heads, t, d}).requires_grad_(true);
  auto v = at::randn({batch, kv_heads, t, d}).requires_grad_(true);
  auto upstream = at::randn({batch, t, heads * d});
  const auto ref = eager_attention(q, k, v, {});
  const auto ref_grads = torch::autograd::grad({ref}, {q, k, v}, {upstream});
  const auto out = full_attention(q, k, v);
  ASSERT_NE(out.grad_fn(), nullptr);
  EXPECT_THAT(out.grad_fn()->name(), ::testing::HasSubstr("BlockAttentionFunction"));
  EXPECT_TRUE(test::all_close("out", out, ref, 1e-5));
  const auto grads = torch::autograd::grad({out}, {q, k, v}, {upstream});
  EXPECT_TRUE(test::all_close("dq", grads[0], ref_grads[0], 2e-5));
  EXPECT_TRUE(test::all_close("dk", grads[1], ref_grads[1], 2e-5));
  EXPECT_TRUE(test::all_close("dv", grads[2], ref_grads[2], 2e-5));
  ScopedKernels reference(KernelSet::without(Kernel::vision_attention));
  const auto eager = full_attention(q, k, v);
  EXPECT_THAT(eager.grad_fn()->name(), ::testing::Not(::testing::HasSubstr("BlockAttentionFunction")));
  EXPECT_TRUE(torch::equal(eager, ref));
}

}  // namespace
}  // namespace motif::model
