// PEFT target matching (list = exact or "."-suffix, string = full regex), adapter_config.json
// reading/writing and the rejection of features this port does not implement.
#include "lora/lora_config.h"

#include <fstream>

#include <gmock/gmock.h>
#include <torch/torch.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "lora/inject.h"
#include "tests/support/tiny_llava.h"

namespace motif::lora {
namespace {
using ::testing::HasSubstr;

const std::string kQ = "language_model.model.layers.0.self_attn.q_proj";
const std::string kClipQ = "vision_tower.vision_model.encoder.layers.0.self_attn.q_proj";

TEST(LoraConfig, ScalingFollowsPeft) {
  LoraConfig c;
  c.r = 8;
  c.lora_alpha = 16;
  EXPECT_DOUBLE_EQ(c.scaling(), 2.0);
  c.use_rslora = true;
  EXPECT_DOUBLE_EQ(c.scaling(), 16.0 / std::sqrt(8.0));
}

TEST(LoraConfig, DefaultTargetsLanguageModelOnly) {
  LoraConfig c;
  EXPECT_TRUE(c.matches(kQ));
  EXPECT_TRUE(c.matches("language_model.model.layers.1.mlp.down_proj"));
  EXPECT_FALSE(c.matches(kClipQ));
  EXPECT_FALSE(c.matches("vision_tower.vision_model.encoder.layers.0.self_attn.out_proj"));
  EXPECT_FALSE(c.matches("multi_modal_projector.linear_1"));
  EXPECT_FALSE(c.matches("language_model.lm_head"));
  EXPECT_FALSE(c.matches(kQ + ".lora_A"));  // full match, not search
}

TEST(LoraConfig, ListMatchesExactNameOrDotSuffix) {
  LoraConfig c;
  c.target_modules = {"q_proj", "mlp.up_proj"};
  EXPECT_TRUE(c.matches(kQ));
  EXPECT_TRUE(c.matches(kClipQ));  // why the recipe uses a regex
  EXPECT_TRUE(c.matches("language_model.model.layers.0.mlp.up_proj"));
  EXPECT_TRUE(c.matches("q_proj"));
  EXPECT_FALSE(c.matches("language_model.model.layers.0.self_attn.xq_proj"));
  EXPECT_FALSE(c.matches("language_model.model.layers.0.self_attn.k_proj"));
}

TEST(LoraConfig, RegexMustMatchWholeName) {
  LoraConfig c;
  c.target_regex = R"(language_model\..*\.q_proj)";
  EXPECT_TRUE(c.matches(kQ));
  EXPECT_FALSE(c.matches(kClipQ));
  c.target_regex = "q_proj";  // a substring search would match; PEFT's re.fullmatch does not
  EXPECT_FALSE(c.matches(kQ));
}

TEST(LoraConfig, InjectDefaultNeverTouchesClip) {
  auto model = test_util::load_tiny();
  auto adapter = inject_lora(model, {}, /*seed=*/0);
  EXPECT_EQ(adapter.layers().size(), 14u);
  for (const auto& l : adapter.layers())
    EXPECT_EQ(l.module.rfind("language_model.", 0), 0u) << l.module;
  adapter.unload();
  LoraConfig list;
  list.target_modules = {"q_proj"};
  auto with_clip = inject_lora(model, list, /*seed=*/0);
  EXPECT_EQ(with_clip.layers().size(), 2u + 1u);  // 2 LLaMA layers + the 1 CLIP layer instantiated
}

TEST(LoraConfig, InjectErrorsWhenNothingMatches) {
  auto model = test_util::load_tiny();
  LoraConfig c;
  c.target_regex = ".*nothing_here";
  try {
    inject_lora(model, c, 0);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(".*nothing_here"));
  }
  auto a = inject_lora(model, {}, 0);
  EXPECT_THROW(inject_lora(model, {}, 0), ConfigError);  // twice
}

TEST(AdapterConfigJson, ReadsTheFixture) {
  auto c = read_adapter_config(test::fixture("hf-tiny/adapter_config.json"));
  EXPECT_EQ(c.r, 8);
  EXPECT_DOUBLE_EQ(c.lora_alpha, 16.0);
  EXPECT_DOUBLE_EQ(c.lora_dropout, 0.0);
  EXPECT_TRUE(c.target_modules.empty());
  EXPECT_EQ(c.target_regex, kDefaultTargetRegex);
  EXPECT_EQ(c.task_type, "CAUSAL_LM");
}

std::string write_config(const std::string& json) {
  const auto path = test::temp_dir("cfg") + "/adapter_config.json";
  write_text_atomically(path, json);
  return path;
}

TEST(AdapterConfigJson, WriteReadRoundTripAndMinimalKeys) {
  LoraConfig c;
  c.r = 128;
  c.lora_alpha = 256;
  c.lora_dropout = 0.05;
  c.target_modules = {"q_proj", "v_proj"};
  const auto text = adapter_config_json(c);
  EXPECT_THAT(text, HasSubstr("\"peft_type\": \"LORA\""));
  EXPECT_THAT(text, HasSubstr("\"lora_alpha\": 256,"));
  EXPECT_THAT(text, HasSubstr("\"modules_to_save\": null"));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("use_dora")));
  auto back = read_adapter_config(write_config(text));
  EXPECT_EQ(back.r, 128);
  EXPECT_DOUBLE_EQ(back.lora_alpha, 256);
  EXPECT_DOUBLE_EQ(back.lora_dropout, 0.05);
  EXPECT_EQ(back.target_modules, c.target_modules);
  EXPECT_EQ(adapter_config_json(back), text);
  // Absent keys take PEFT's defaults.
  auto minimal = read_adapter_config(write_config(R"({"peft_type": "LORA"})"));
  EXPECT_EQ(minimal.r, 8);
  EXPECT_DOUBLE_EQ(minimal.lora_alpha, 8);
  EXPECT_TRUE(minimal.target_regex.empty() && minimal.target_modules.empty());
}

void expect_rejected(const std::string& json, const std::string& key) {
  const auto path = write_config(json);
  try {
    read_adapter_config(path);
    ADD_FAILURE() << "accepted: " << json;
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr(key));
  }
}

TEST(AdapterConfigJson, RejectsUnsupportedFeaturesNamingFileAndKey) {
  expect_rejected(R"({"peft_type": "LORA", "use_dora": true})", "use_dora");
  expect_rejected(R"({"peft_type": "LORA", "fan_in_fan_out": true})", "fan_in_fan_out");
  expect_rejected(R"({"peft_type": "LORA", "bias": "all"})", "bias");
  expect_rejected(R"({"peft_type": "LORA", "modules_to_save": ["multi_modal_projector"]})",
                  "modules_to_save");
  expect_rejected(R"({"peft_type": "LORA", "rank_pattern": {"q_proj": 4}})", "rank_pattern");
  expect_rejected(R"({"peft_type": "IA3"})", "peft_type");
  expect_rejected(R"({"r": 8})", "peft_type");
  expect_rejected(R"({"peft_type": "LORA", "r": "eight"})", "\"r\"");
  expect_rejected(R"({"peft_type": "LORA", "r": 0})", "r = 0");
  expect_rejected(R"({"peft_type": "LORA", "target_modules": 3})", "target_modules");
  expect_rejected(R"({"peft_type": "LORA", "target_modules": "(unclosed"})", "target_modules");
  expect_rejected(R"({"peft_type": "LORA", )", "JSON");
}

}  // namespace
}  // namespace motif::lora
