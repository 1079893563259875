// Parity of the LibTorch LLaVA-1.5 forward against transformers 4.40 goldens (hf-tiny fixture),
// for every checkpoint layout. Tolerances from the fixture README: intermediates 1e-5 abs,
// logits 1e-4 abs, loss 1e-4 relative. Pad rows (merged mask 0) carry no meaning and are excluded.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include "model/config.h"
#include "model/llava.h"
#include "tests/support/test_support.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"
#include "weights/weight_loader.h"

namespace motif::model {
namespace {

struct Golden {
  std::shared_ptr<weights::SafetensorsFile> inputs = weights::SafetensorsFile::open(test::fixture("hf-tiny/inputs.safetensors"));
  std::shared_ptr<weights::SafetensorsFile> golden = weights::SafetensorsFile::open(test::fixture("hf-tiny/golden.safetensors"));
  at::Tensor in(const std::string& n) const { return inputs->tensor(n); }
  at::Tensor gold(const std::string& n) const { return golden->tensor(n); }
};

Llava load_tiny(const std::string& checkpoint_rel) {
  auto config = load_hf_config(test::fixture("hf-tiny/config.json"));
  Llava model(config, at::TensorOptions().dtype(at::kFloat));
  weights::load_weights(*model, config, *weights::open_tensor_source(test::fixture(checkpoint_rel)));
  model->eval();
  return model;
}

LlavaOutput run(Llava& model, const Golden& g, Taps* taps) {
  at::NoGradGuard no_grad;
  LlavaInputs in{g.in("input_ids"), g.in("attention_mask"), g.in("labels"), g.in("pixel_values"), {}};
  ForwardOptions opts;
  opts.taps = taps;
  return model->forward(in, opts);
}

// Rows of a [B, T, ...] tensor where the merged mask is 1.
at::Tensor real_rows(const at::Tensor& t, const at::Tensor& mask) { return t.index({mask.to(at::kBool)}); }

class LayoutParity : public ::testing::TestWithParam<const char*> {};

TEST_P(LayoutParity, MatchesHuggingFaceGoldens) {
  Golden g;
  auto model = load_tiny(GetParam());
  Taps taps;
  auto out = run(model, g, &taps);
  const auto mask = g.gold("merged_attention_mask");
  EXPECT_TRUE(test::all_close("vision_hidden_state_layer_m2", taps.at("vision_selected_hidden_state"),
                              g.gold("vision_hidden_state_layer_m2"), 1e-5));
  EXPECT_TRUE(test::all_close("vision_selected_features", out.vision_features,
                              g.gold("vision_selected_features"), 1e-5));
  EXPECT_TRUE(test::all_close("image_features", out.image_features, g.gold("image_features"), 1e-5));
  EXPECT_TRUE(torch::equal(out.merged.attention_mask, mask));
  EXPECT_TRUE(torch::equal(out.merged.position_ids, g.gold("merged_position_ids")));
  EXPECT_TRUE(torch::equal(out.merged.labels, g.gold("merged_labels")));
  EXPECT_TRUE(test::all_close("merged_inputs_embeds", out.merged.inputs_embeds,
                              g.gold("merged_inputs_embeds"), 1e-5));
  const auto mask0 = mask[0].to(at::kBool);
  for (int i = 0; i < 2; ++i) {
    const auto name = "decoder_layer_" + std::to_string(i) + "_output";
    EXPECT_TRUE(test::all_close(name, taps.at(name)[0].index({mask0}),
                                g.gold("sample0." + name).index({mask0}), 1e-5));
  }
  EXPECT_TRUE(test::all_close("final_norm_output", taps.at("final_norm_output")[0].index({mask0}),
                              g.gold("sample0.final_norm_output").index({mask0}), 1e-5));
  EXPECT_TRUE(test::all_close("logits", real_rows(out.logits, mask), real_rows(g.gold("logits"), mask), 1e-4));
  EXPECT_TRUE(test::rel_close("loss", out.loss, g.gold("loss"), 1e-4));
}

INSTANTIATE_TEST_SUITE_P(AllLayouts, LayoutParity,
                         ::testing::Values("hf-tiny/model.safetensors",
                                           "hf-tiny/model_original_layout.safetensors",
                                           "hf-tiny/sharded-hf", "hf-tiny/original-bin"));

TEST(LlavaForward, AnswerOnlyHeadGivesTheSameLossAndLogits) {
  Golden g;
  auto model = load_tiny("hf-tiny/model.safetensors");
  at::NoGradGuard no_grad;
  LlavaInputs in{g.in("input_ids"), g.in("attention_mask"), g.in("labels"), g.in("pixel_values"), {}};
  ForwardOptions opts;
  opts.full_logits = false;
  // The answer digit is predicted at the position before it in the merged sequence.
  auto [where, targets] = supervised_positions(g.gold("merged_labels"), g.gold("merged_attention_mask"), -100);
  ASSERT_EQ(where.size(0), 2);
  opts.logit_positions = where.select(1, 1).unsqueeze(1);  // (B=2, K=1), one answer per sample
  auto out = model->forward(in, opts);
  EXPECT_TRUE(test::rel_close("loss", out.loss, g.gold("loss"), 1e-4));
  auto expected = g.gold("logits").index({where.select(1, 0), where.select(1, 1)}).unsqueeze(1);
  EXPECT_TRUE(test::all_close("answer logits", out.logits, expected, 1e-4));
}

TEST(LlavaForward, PrecomputedVisionFeaturesEqualPixels) {
  Golden g;
  auto model = load_tiny("hf-tiny/model.safetensors");
  at::NoGradGuard no_grad;
  LlavaInputs in{g.in("input_ids"), g.in("attention_mask"), g.in("labels"), {}, g.gold("vision_selected_features")};
  auto out = model->forward(in, {});
  const auto mask = g.gold("merged_attention_mask");
  EXPECT_TRUE(test::all_close("logits", real_rows(out.logits, mask), real_rows(g.gold("logits"), mask), 1e-4));
}

TEST(LlavaForward, ExpandedImagePlaceholdersEqualSingleOnes) {
  Golden g;
  auto model = load_tiny("hf-tiny/model.safetensors");
  at::NoGradGuard no_grad;
  // Newer llava-hf processors repeat <image> P times; the model must accept both.
  auto ids = g.in("input_ids"), attn = g.in("attention_mask"), labels = g.in("labels");
  const int64_t image_id = 512, P = 4;
  std::vector<at::Tensor> rows_ids, rows_mask, rows_labels;
  for (int64_t b = 0; b < ids.size(0); ++b) {
    auto pos = (ids[b] == image_id).nonzero().item<int64_t>();
    rows_ids.push_back(at::cat({ids[b].slice(0, 0, pos), at::full({P - 1}, image_id, at::kLong), ids[b].slice(0, pos)}));
    rows_mask.push_back(at::cat({attn[b].slice(0, 0, pos), at::ones({P - 1}, at::kLong), attn[b].slice(0, pos)}));
    rows_labels.push_back(at::cat({labels[b].slice(0, 0, pos), at::full({P - 1}, -100, at::kLong), labels[b].slice(0, pos)}));
  }
  LlavaInputs in{at::stack(rows_ids), at::stack(rows_mask), at::stack(rows_labels), g.in("pixel_values"), {}};
  auto out = model->forward(in, {});
  const auto mask = g.gold("merged_attention_mask");
  EXPECT_TRUE(test::all_close("logits", real_rows(out.logits, mask), real_rows(g.gold("logits"), mask), 1e-4));
}

}  // namespace
}  // namespace motif::model
