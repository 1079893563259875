// FLOP counts of a step, checked against the products written out by hand for the hf-tiny shapes.
#include <gtest/gtest.h>

#include "bench/step_flops.h"
#include "model/config.h"
#include "tests/support/test_support.h"

namespace motif::bench {
namespace {

model::LlavaConfig tiny() { return model::load_hf_config(test::fixture("hf-tiny/config.json")); }

// Decoder FLOPs by hand: per layer k,v on every token; q, o, MLP and attention for the queries.
double decoder_by_hand(const model::LlamaConfig& c, double rows, double tokens, double keys, bool answer_only_last) {
  const double d = static_cast<double>(c.hidden_size), f = static_cast<double>(c.intermediate_size);
  const double kv = static_cast<double>(c.num_key_value_heads * c.head_dim());
  double total = 0;
  for (int64_t i = 0; i < c.num_hidden_layers; ++i) {
    const double queries = answer_only_last && i + 1 == c.num_hidden_layers ? 1 : tokens;
    total += 2 * rows * tokens * d * kv * 2;                      // k, v
    total += 2 * rows * queries * (d * d * 2 + d * f * 3);        // q, o, gate, up, down
    total += 2 * 2 * rows * queries * keys * d;                   // QKᵀ, PV
  }
  return total;
}

// Two plain prompts of 40 merged tokens, one image each.
StepShape plain_pair(bool backward) {
  StepShape s;
  s.images = 2;
  s.rows = 2;
  s.sequence = 40;
  s.backward = backward;
  return s;
}

TEST(StepFlops, PlainForwardCountsTheAnswerOnlyLastLayer) {
  const auto c = tiny();
  const StepShape s = plain_pair(false);
  const auto got = count_step_flops(c, s);
  const double d = static_cast<double>(c.text.hidden_size), dv = static_cast<double>(c.vision.hidden_size);
  const double patches = static_cast<double>(c.image_tokens());
  const double projector = 2 * 2 * patches * (dv * d + d * d);
  const double head = 2 * 2 * d * static_cast<double>(c.text.vocab_size);
  EXPECT_DOUBLE_EQ(got.forward, projector + decoder_by_hand(c.text, 2, 40, 40, true) + head);
  EXPECT_EQ(got.backward, 0.0);  // scoring has no backward
  EXPECT_GT(got.vision, 0.0);
}

TEST(StepFlops, CausalBlocksCountOnlyTheScoredKeyBlocks) {
  EXPECT_DOUBLE_EQ(causal_score_pairs(40, 1), 1600.0);
  EXPECT_DOUBLE_EQ(causal_score_pairs(8, 2), 4 * 4 + 4 * 8);
  EXPECT_DOUBLE_EQ(causal_score_pairs(10, 3), 3 * 3 + 3 * 6 + 4 * 10);  // rows [0,3) [3,6) [6,10)
  const auto c = tiny();
  const StepShape full = plain_pair(true);
  StepShape blocked = full;
  blocked.causal_blocks = 4;
  const auto a = count_step_flops(c, full), b = count_step_flops(c, blocked);
  // Every layer but the answer-only last one scores 40·40 - pairs(40, 4) fewer query-key pairs.
  const double d = static_cast<double>(c.text.hidden_size);
  const double skipped = (1600.0 - causal_score_pairs(40, 4)) * 2 * 2 * 2 * d *
                         static_cast<double>(c.text.num_hidden_layers - 1);
  EXPECT_DOUBLE_EQ(a.forward - b.forward, skipped);
  EXPECT_DOUBLE_EQ(a.backward - b.backward, 2 * skipped);
  EXPECT_EQ(a.vision, b.vision);
}

TEST(StepFlops, SharedPrefixCountsPrefixOnceAndLessThanUnshared) {
  const auto c = tiny();
  StepShape shared;
  shared.images = 1;
  shared.shared_prefix = true;
  shared.groups = 1;
  shared.rows = 11;
  shared.prefix = 30;
  shared.continuation = 12;
  shared.sequence = 42;
  shared.backward = false;
  StepShape unshared = shared;
  unshared.shared_prefix = false;
  unshared.images = 11;
  const auto a = count_step_flops(c, shared), b = count_step_flops(c, unshared);
  const double d = static_cast<double>(c.text.hidden_size);
  const double kv = static_cast<double>(c.text.num_key_value_heads * c.text.head_dim());
  const double patches = static_cast<double>(c.image_tokens()), dv = static_cast<double>(c.vision.hidden_size);
  // Prefix: every layer but the last in full, the last keys/values only.
  auto prefix_cfg = c.text;
  prefix_cfg.num_hidden_layers -= 1;
  const double prefix = decoder_by_hand(prefix_cfg, 1, 30, 30, false) + 2 * 30 * d * kv * 2;
  const double continuations = decoder_by_hand(c.text, 11, 12, 42, true);
  const double projector = 2 * patches * (dv * d + d * d);
  const double head = 2 * 11 * d * static_cast<double>(c.text.vocab_size);
  EXPECT_DOUBLE_EQ(a.forward, projector + prefix + continuations + head);
  EXPECT_LT(a.forward, b.forward / 2);  // 30 + 11·12 tokens instead of 11·42
  EXPECT_DOUBLE_EQ(b.vision, 11 * a.vision);
}

TEST(StepFlops, TrainingBackwardWithFrozenBaseIsInputGradientsPlusLora) {
  const auto c = tiny();
  StepShape s;
  s.images = 1;
  s.rows = 1;
  s.sequence = 20;
  s.backward = true;
  const auto frozen = count_step_flops(c, s);
  s.lora_rank = 4;
  const auto lora = count_step_flops(c, s);
  // Attention products get two operand gradients; linears one (dX); the backward is about 1-2x the forward.
  EXPECT_GT(frozen.backward, frozen.forward);
  EXPECT_LT(frozen.backward, 2 * frozen.forward);
  EXPECT_GT(lora.backward - frozen.backward, 2 * (lora.forward - frozen.forward) - 1e-6);
}

// Gradient checkpointing: the backward adds exactly the decoder layers' forward (not the
// projector's, not the head's); the forward count is unchanged.
TEST(StepFlops, CheckpointedLayersCountTheirRecomputedForward) {
  const auto c = tiny();
  StepShape s = plain_pair(true);
  s.lora_rank = 4;
  const auto plain = count_step_flops(c, s);
  s.recompute_layers = true;
  const auto checkpointed = count_step_flops(c, s);
  StepShape no_lora = plain_pair(false);
  const double d = static_cast<double>(c.text.hidden_size), dv = static_cast<double>(c.vision.hidden_size);
  const double projector = 2 * 2 * static_cast<double>(c.image_tokens()) * (dv * d + d * d);
  const double head = 2 * 2 * d * static_cast<double>(c.text.vocab_size);
  EXPECT_EQ(checkpointed.forward, plain.forward);
  EXPECT_DOUBLE_EQ(checkpointed.backward - plain.backward, plain.forward - projector - head);
  // Scoring never recomputes.
  no_lora.recompute_layers = true;
  EXPECT_EQ(count_step_flops(c, no_lora).backward, 0.0);
}

}  // namespace
}  // namespace motif::bench
