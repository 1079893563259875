// The detector read-out against the hf-tiny goldens (tests/fixtures/HF_TINY_README.md):
// golden.safetensors `logits` [B, T, V] are HF 4.40's forward on inputs.safetensors; the answer
// digit is the one label != -100 of `merged_labels` [B, T], so the logits predicting it sit one
// position earlier. The "0"/"1" columns are the fixture tokenizer's piece ids.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "common/error.h"
#include "eval/detector.h"
#include "processor/image_preprocess.h"
#include "tests/support/test_support.h"
#include "train/session.h"
#include "weights/safetensors.h"

namespace motif::eval {
namespace {

// Per-sample logits tolerance of the fixture README (atol 1e-4 on logits): the difference of two
// logits moves by at most 2e-4, P(1) = sigmoid(diff) by at most a quarter of that.
constexpr double kLogitTol = 1e-4;

struct Goldens {
  std::shared_ptr<weights::SafetensorsFile> inputs = weights::SafetensorsFile::open(test::fixture("hf-tiny/inputs.safetensors"));
  std::shared_ptr<weights::SafetensorsFile> golden = weights::SafetensorsFile::open(test::fixture("hf-tiny/golden.safetensors"));
  std::shared_ptr<processor::Tokenizer> tok = processor::Tokenizer::load(test::fixture("hf-tiny/tokenizer/tokenizer.model"));
  int64_t zero_id = tok->piece_to_id("0"), one_id = tok->piece_to_id("1");

  // Merged position whose logits predict the answer digit, per sample.
  std::vector<int64_t> answer_positions() const {
    const auto labels = golden->tensor("merged_labels");  // (B, T)
    std::vector<int64_t> out;
    for (int64_t b = 0; b < labels.size(0); ++b) {
      const auto idx = labels[b].ne(-100).nonzero().flatten();
      EXPECT_EQ(idx.numel(), 1) << "sample " << b << ": expected exactly one supervised position";
      out.push_back(idx[0].item<int64_t>() - 1);
    }
    return out;
  }
  // (B, V) golden logits at the answer positions.
  at::Tensor answer_logits() const {
    const auto logits = golden->tensor("logits");  // (B, T, V)
    const auto pos = answer_positions();
    std::vector<at::Tensor> rows;
    for (size_t b = 0; b < pos.size(); ++b) rows.push_back(logits[static_cast<int64_t>(b)][pos[b]]);
    return at::stack(rows);
  }
};

// softmax([l0, l1])[1] in double, written out independently of the code under test.
double softmax_p1(double l0, double l1) {
  const double m = std::max(l0, l1);
  const double e0 = std::exp(l0 - m), e1 = std::exp(l1 - m);
  return e1 / (e0 + e1);
}

train::Session tiny_session() {
  train::TrainConfig c;
  c.source_file = "<test>";
  c.model.weights = test::fixture("hf-tiny/model.safetensors");
  c.model.config = test::fixture("hf-tiny/config.json");
  c.tokenizer = test::fixture("hf-tiny/tokenizer/tokenizer.model");
  c.data.shards = "-";
  c.data.system_prompt = processor::SystemPrompt::kCuriousHuman;  // what inputs.safetensors uses
  c.data.question = processor::QuestionTemplate::kFixturePlaceholder;
  c.lora.enabled = false;
  c.validate();
  auto s = train::open_session(c);
  s.model->eval();
  return s;
}

TEST(DetectorReadOut, GoldenLogitsGiveSoftmaxOverZeroAndOne) {
  Goldens g;
  ASSERT_NE(g.zero_id, g.tok->unk_id());
  ASSERT_NE(g.one_id, g.tok->unk_id());
  ASSERT_NE(g.zero_id, g.one_id);
  const auto logits = g.answer_logits();  // (B, V)
  const auto scored = score_answer_logits(logits, g.zero_id, g.one_id);
  ASSERT_EQ(scored.size(), 2u);
  const auto ld = logits.to(at::kDouble);
  for (size_t b = 0; b < scored.size(); ++b) {
    const double l0 = ld[static_cast<int64_t>(b)][g.zero_id].item<double>();
    const double l1 = ld[static_cast<int64_t>(b)][g.one_id].item<double>();
    EXPECT_NEAR(scored[b].p1, softmax_p1(l0, l1), 1e-15) << "sample " << b;
    EXPECT_DOUBLE_EQ(scored[b].logit_diff, l1 - l0) << "sample " << b;
    EXPECT_GE(scored[b].p1, 0.0);
    EXPECT_LE(scored[b].p1, 1.0);
  }
  // The two goldens are different prompts: a read-out ignoring the sample would give equal values.
  EXPECT_NE(scored[0].p1, scored[1].p1);
}

TEST(DetectorReadOut, RejectsBadShapesAndIds) {
  EXPECT_THROW(score_answer_logits(at::zeros({2, 3, 4}), 0, 1), motif::Error);
  EXPECT_THROW(score_answer_logits(at::zeros({2, 4}), 0, 4), motif::Error);
  const auto s = score_answer_logits(at::tensor({1000.0f, 1001.0f}).reshape({1, 2}), 0, 1);
  EXPECT_NEAR(s[0].p1, 1.0 / (1.0 + std::exp(-1.0)), 1e-12);  // no overflow
}

TEST(DetectorReadOut, ScoreBatchOnHfTinyMatchesGoldenLogits) {
  Goldens g;
  auto session = tiny_session();
  ASSERT_EQ(session.builder->digit_id(0), g.zero_id);
  ASSERT_EQ(session.builder->digit_id(1), g.one_id);
  const auto expected = score_answer_logits(g.answer_logits(), g.zero_id, g.one_id);

  // 1. The fixture's own input tensors, answer positions from the golden merged labels.
  train::Batch batch;
  batch.inputs = {g.inputs->tensor("input_ids"), g.inputs->tensor("attention_mask"), g.inputs->tensor("labels"),
                  g.inputs->tensor("pixel_values"), {}};
  batch.answer_positions = at::tensor(g.answer_positions(), at::kLong);
  const auto got = score_batch(session.model, *session.builder, batch);
  ASSERT_EQ(got.size(), expected.size());
  for (size_t b = 0; b < got.size(); ++b) {
    EXPECT_NEAR(got[b].logit_diff, expected[b].logit_diff, 2 * kLogitTol) << "sample " << b;
    EXPECT_NEAR(got[b].p1, expected[b].p1, 0.5 * kLogitTol) << "sample " << b;
  }

  // 2. Sample 0 rebuilt the way score/rank build it: image file + task + motion through the
  //    BatchBuilder (Pillow-exact preprocessing, vicuna_v1 prompt, answer position).
  const auto prompts = nlohmann::json::parse(g.inputs->metadata().at("prompts"));
  std::smatch m;
  const std::string p0 = prompts[0].get<std::string>();
  ASSERT_TRUE(std::regex_search(p0, m, std::regex("The robot is asked to (.*)\\. The motion is: (.*)\\. Does")));
  train::Example ex;
  ex.image = processor::load_rgb(test::fixture("hf-tiny/images/input0_random_40x32.png"));
  ex.task = m[1];
  ex.motion = m[2];
  ex.label = 1;
  const auto built = session.builder->build({ex});
  const int64_t n = built.inputs.input_ids.size(1);
  EXPECT_TRUE(torch::equal(built.inputs.input_ids[0], g.inputs->tensor("input_ids")[0].slice(0, 0, n)));
  EXPECT_TRUE(torch::equal(built.inputs.pixel_values[0], g.inputs->tensor("pixel_values")[0]));
  EXPECT_EQ(built.answer_positions[0].item<int64_t>(), g.answer_positions()[0]);
  const auto single = score_batch(session.model, *session.builder, built);
  EXPECT_NEAR(single[0].logit_diff, expected[0].logit_diff, 2 * kLogitTol);
  EXPECT_NEAR(single[0].p1, expected[0].p1, 0.5 * kLogitTol);

  // 3. score_examples batches without changing the values.
  const auto via_examples = score_examples(session.model, *session.builder, {ex, ex, ex}, 2);
  ASSERT_EQ(via_examples.size(), 3u);
  for (const auto& s : via_examples) EXPECT_NEAR(s.p1, single[0].p1, 1e-6);

  // 4. `motif score`'s shared prefix: one image, several motions as one group per batch — the
  //    same scores as each motion on its own.
  std::vector<train::Example> motions;
  for (const char* motion : {"", " slowly", " twice, then stop"}) {
    train::Example e = ex;
    e.motion = ex.motion + motion;
    e.demo_id = "one image";
    motions.push_back(e);
  }
  const auto separate = score_examples(session.model, *session.builder, motions, 8);
  for (const int64_t group_batch : {8, 2}) {
    const auto grouped =
        score_examples(session.model, *session.builder, motions, group_batch, {}, /*shared_prefix=*/true);
    ASSERT_EQ(grouped.size(), separate.size());
    for (size_t i = 0; i < grouped.size(); ++i) {
      EXPECT_NEAR(grouped[i].logit_diff, separate[i].logit_diff, 1e-5) << "motion " << i << ", batch " << group_batch;
      EXPECT_NEAR(grouped[i].p1, separate[i].p1, 1e-5) << "motion " << i << ", batch " << group_batch;
    }
  }
  EXPECT_GT(std::abs(separate[0].logit_diff - separate[2].logit_diff), 1e-4) << "the motions should score differently";
}

}  // namespace
}  // namespace motif::eval
