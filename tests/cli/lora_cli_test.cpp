// `motif forward --adapter DIR [--grads]` and `motif merge` against the PEFT goldens.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <fstream>

#include "common/output_policy.h"
#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "tests/support/tiny_llava.h"
#include "weights/checkpoint.h"

namespace motif::lora {
namespace {
using test_util::real_rows;
using ::testing::HasSubstr;

struct CliLora : ::testing::Test {
  std::string dir = test::temp_dir("cli_lora");
  std::string adapter = test_util::peft_fixture_folder("cli_lora");
  std::shared_ptr<weights::SafetensorsFile> gold =
      test_util::open_fixture("hf-tiny/golden_lora.safetensors");
  at::Tensor mask =
      test_util::open_fixture("hf-tiny/golden.safetensors")->tensor("merged_attention_mask");

  std::string forward(const std::string& model, const std::string& extra, const std::string& out) {
    return fmt::format("{} forward --model {} --inputs {} --out {} {}",
                       test::motif_binary(),
                       model,
                       test::fixture("hf-tiny/inputs.safetensors"),
                       out,
                       extra);
  }
};

TEST_F(CliLora, ForwardWithAdapterAndGradsMatchesPeft) {
  std::string log;
  const auto out_path = dir + "/out.safetensors";
  ASSERT_EQ(
      test::run_command(
          forward(test::fixture("hf-tiny"), "--adapter " + adapter + " --grads", out_path), &log),
      0)
      << log;
  auto out = weights::SafetensorsFile::open(out_path);
  EXPECT_TRUE(test::all_close("logits",
                              real_rows(out->tensor("logits"), mask),
                              real_rows(gold->tensor("logits"), mask),
                              1e-4));
  EXPECT_TRUE(test::rel_close("loss", out->tensor("loss"), gold->tensor("loss"), 1e-4));
  size_t grads = 0;
  for (const auto& [name, info] : gold->tensors()) {
    if (name.rfind("grad.", 0) != 0)
      continue;
    ++grads;
    ASSERT_TRUE(out->contains(name)) << name;
    EXPECT_TRUE(test::rel_close(name, out->tensor(name), gold->tensor(name), 1e-4));
  }
  EXPECT_EQ(grads, 32u);
  size_t ours = 0;
  for (const auto& item : out->tensors()) ours += item.first.rfind("grad.", 0) == 0 ? 1 : 0;
  EXPECT_EQ(ours, grads);
}

TEST_F(CliLora, GradsWithoutLabelsOrAdapterIsAnError) {
  std::string log;
  EXPECT_NE(
      test::run_command(forward(test::fixture("hf-tiny"), "--grads", dir + "/x.safetensors"), &log),
      0);
  EXPECT_THAT(log, HasSubstr("--grads needs --adapter"));
  // Inputs without labels.
  auto in = test_util::open_fixture("hf-tiny/inputs.safetensors");
  const auto no_labels = dir + "/no_labels.safetensors";
  weights::write_safetensors(no_labels,
                           {{"input_ids", in->tensor("input_ids")},
                            {"attention_mask", in->tensor("attention_mask")},
                            {"pixel_values", in->tensor("pixel_values")}});
  const auto cmd =
      fmt::format("{} forward --model {} --inputs {} --out {}/y.safetensors --adapter {} --grads",
                  test::motif_binary(),
                  test::fixture("hf-tiny"),
                  no_labels,
                  dir,
                  adapter);
  EXPECT_NE(test::run_command(cmd, &log), 0);
  EXPECT_THAT(log, HasSubstr("labels"));
  EXPECT_THAT(log, HasSubstr(no_labels));
}

TEST_F(CliLora, MergeThenForwardEqualsAdapterForward) {
  std::string log;
  const auto merge = fmt::format("{} merge --model {} --adapter {} --out {}/merged",
                                 test::motif_binary(),
                                 test::fixture("hf-tiny"),
                                 adapter,
                                 dir);
  ASSERT_EQ(test::run_command(merge, &log), 0) << log;
  auto merged = weights::SafetensorsFile::open(dir + "/merged/model.safetensors");
  for (const auto& item : merged->tensors())
    EXPECT_EQ(item.first.find("lora_"), std::string::npos) << item.first;
  EXPECT_EQ(merged->tensors().size(), test_util::load_tiny()->named_parameters().size());
  ASSERT_EQ(test::run_command(forward(dir + "/merged", "", dir + "/m.safetensors"), &log), 0)
      << log;
  auto out = weights::SafetensorsFile::open(dir + "/m.safetensors");
  EXPECT_TRUE(test::all_close("merged logits",
                              real_rows(out->tensor("logits"), mask),
                              real_rows(gold->tensor("logits"), mask),
                              1e-4));
  EXPECT_TRUE(test::rel_close("merged loss", out->tensor("loss"), gold->tensor("loss"), 1e-4));
  // bf16 output stores BF16 tensors.
  ASSERT_EQ(test::run_command(merge + "_bf16 --dtype bf16", &log), 0) << log;
  EXPECT_EQ(weights::SafetensorsFile::open(dir + "/merged_bf16/model.safetensors")
                ->info("language_model.model.layers.0.self_attn.q_proj.weight")
                .dtype,
            "BF16");
  // The adapter it reads, and a trained adapter folder (another kind of output), are never replaced.
  const auto adapter_bytes = test::read_file(adapter + "/adapter_model.safetensors");
  EXPECT_EQ(test::run_command(fmt::format("{} merge --model {} --adapter {} --out {} --force", test::motif_binary(),
                                          test::fixture("hf-tiny"), adapter, adapter), &log), 2) << log;
  EXPECT_THAT(log, ::testing::HasSubstr("an input of this command"));
  EXPECT_TRUE(test::read_file(adapter + "/adapter_model.safetensors") == adapter_bytes);
  const auto trained = dir + "/run/adapter";
  write_output_folder({trained, OutputKind::kAdapter}, [](const std::string& tmp) {
    std::ofstream(tmp + "/adapter_config.json") << "{}";
  });
  EXPECT_EQ(test::run_command(merge.substr(0, merge.rfind("--out")) + "--out " + trained, &log), 2) << log;
  EXPECT_THAT(log, ::testing::HasSubstr("holds motif's adapter output"));
  EXPECT_EQ(test::read_file(trained + "/adapter_config.json"), "{}");
}

// merge streams the base as its file stores it: a bf16 base merged into f32 must equal the merge of
// the same base loaded in fp32 (bf16 → fp32 is exact), and the adapter's fp32 projector must reach
// the output unrounded.
TEST_F(CliLora, MergeOfABf16BaseEqualsTheFp32MergeAndKeepsTheProjectorExact) {
  std::string log;
  const auto m = test::motif_binary();
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {} --out {}/bf16 --dtype bf16", m,
                                          test::fixture("hf-tiny"), dir), &log), 0) << log;
  const auto trained = dir + "/trained";
  {
    auto model = test_util::load_tiny();
    LoraConfig config;
    config.r = 4;
    config.lora_alpha = 8;
    auto injected = inject_lora(model, config, /*seed=*/1);
    at::NoGradGuard no_grad;
    auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
    for (const auto& layer : injected.layers()) layer.delta->lora_B().normal_(0.0, 0.05, gen);
    for (auto& p : model->multi_modal_projector->parameters()) p.normal_(0.0, 0.05, gen);  // not bf16 values
    save_adapter(trained, injected, model);
  }
  ASSERT_EQ(test::run_command(fmt::format("{} merge --model {}/bf16 --adapter {} --out {}/merged32", m, dir,
                                          trained, dir), &log), 0) << log;
  weights::ModelSpec spec;
  spec.weights = dir + "/bf16";
  spec.dtype = at::kFloat;
  auto reference = weights::load_model(spec);
  load_adapter(trained, reference.model).merge_and_unload();
  auto merged = weights::SafetensorsFile::open(dir + "/merged32/model.safetensors");
  const auto params = reference.model->named_parameters(/*recurse=*/true);
  ASSERT_EQ(merged->tensors().size(), params.size());
  for (const auto& item : params) {
    EXPECT_TRUE(at::equal(merged->tensor(item.key()), item.value())) << item.key();
  }
  auto projector = weights::SafetensorsFile::open(trained + "/non_lora_trainables.safetensors");
  const auto stored = projector->tensor("base_model.model.multi_modal_projector.linear_1.weight");
  EXPECT_TRUE(at::equal(merged->tensor("multi_modal_projector.linear_1.weight"), stored));
  EXPECT_FALSE(at::equal(stored, stored.to(at::kBFloat16).to(at::kFloat))) << "the test needs non-bf16 values";
}

}  // namespace
}  // namespace motif::lora
