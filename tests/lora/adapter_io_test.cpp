// Adapter folders: byte-stable save → load → save, same logits after reload, strict loading with
// errors that name the file and key, the projector beside the adapter.
#include "lora/adapter_io.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include <gmock/gmock.h>
#include <torch/torch.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "lora/inject.h"
#include "tests/support/tiny_llava.h"

namespace motif::lora {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  EXPECT_TRUE(f.good()) << path;
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(AdapterIo, SaveLoadSaveIsByteStable) {
  const auto dir = test::temp_dir("io");
  auto model = test_util::load_tiny();
  auto adapter = load_adapter(test_util::peft_fixture_folder("io"), model);
  save_adapter(dir + "/a", adapter, model);
  // Keys, dtypes and shapes exactly as PEFT wrote them; metadata only format=pt.
  auto ours = weights::SafetensorsFile::open(dir + "/a/adapter_model.safetensors");
  auto peft = test_util::open_fixture("hf-tiny/lora_adapter.safetensors");
  ASSERT_EQ(ours->tensors().size(), peft->tensors().size());
  for (const auto& [name, info] : peft->tensors()) {
    ASSERT_TRUE(ours->contains(name)) << name;
    EXPECT_EQ(ours->info(name).dtype, "F32");
    EXPECT_EQ(ours->info(name).shape, info.shape) << name;
    EXPECT_TRUE(torch::equal(ours->tensor(name), peft->tensor(name))) << name;
  }
  EXPECT_EQ(ours->metadata(), (std::map<std::string, std::string>{{"format", "pt"}}));
  auto proj = weights::SafetensorsFile::open(dir + "/a/non_lora_trainables.safetensors");
  EXPECT_TRUE(proj->contains("base_model.model.multi_modal_projector.linear_1.weight"));
  EXPECT_EQ(proj->tensors().size(), 4u);

  auto model2 = test_util::load_tiny();
  auto again = load_adapter(dir + "/a", model2);
  save_adapter(dir + "/b", again, model2);
  for (const char* f : {kAdapterConfigFile, kAdapterWeightsFile, kProjectorFile}) {
    EXPECT_EQ(bytes(dir + "/a/" + f), bytes(dir + "/b/" + f)) << f;
  }
  // Saving over an existing folder replaces it.
  save_adapter(dir + "/b", again, model2);
  EXPECT_EQ(bytes(dir + "/a/" + kAdapterWeightsFile), bytes(dir + "/b/" + kAdapterWeightsFile));
}

TEST(AdapterIo, TrainedProjectorTravelsWithTheAdapter) {
  const auto dir = test::temp_dir("proj");
  auto model = test_util::load_tiny();
  auto adapter = inject_lora(model, {}, /*seed=*/1);
  {
    at::NoGradGuard no_grad;
    model->multi_modal_projector->linear_2->bias.add_(1.0);
    adapter.layers()[0].delta->lora_B().fill_(0.5);
  }
  save_adapter(dir + "/a", adapter, model);
  auto in = test_util::tiny_inputs();
  at::NoGradGuard no_grad;
  auto expected = model->forward(in, {}).logits;
  auto fresh = test_util::load_tiny();
  load_adapter(dir + "/a", fresh);
  EXPECT_TRUE(torch::equal(fresh->forward(in, {}).logits, expected));
}

// Writes a PEFT folder whose adapter_model.safetensors is the fixture's, edited by `edit`.
std::string edited_folder(
    const std::string& tag,
    const std::function<void(std::vector<std::pair<std::string, at::Tensor>>&)>& edit) {
  const auto dir = test_util::peft_fixture_folder(tag);
  auto f = test_util::open_fixture("hf-tiny/lora_adapter.safetensors");
  std::vector<std::pair<std::string, at::Tensor>> tensors;
  for (const auto& item : f->tensors())
    tensors.emplace_back(item.first, f->tensor(item.first).clone());
  edit(tensors);
  weights::write_safetensors(dir + "/adapter_model.safetensors", tensors);
  return dir;
}

void expect_load_error(const std::string& dir, const std::vector<std::string>& parts) {
  auto model = test_util::load_tiny();
  try {
    load_adapter(dir, model);
    ADD_FAILURE() << "loaded " << dir;
  } catch (const Error& e) {
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  }
  // The failed load left no LoRA behind.
  for (const auto& item : model->named_parameters()) {
    EXPECT_EQ(item.key().find("lora_"), std::string::npos) << item.key();
  }
}

const std::string kKey = "base_model.model.language_model.model.layers.1.mlp.up_proj.lora_B.weight";

TEST(AdapterIo, MissingKeyNamesFileAndKey) {
  const auto dir = edited_folder("missing", [](auto& t) {
    t.erase(std::remove_if(t.begin(), t.end(), [](auto& p) { return p.first == kKey; }), t.end());
  });
  expect_load_error(dir, {dir + "/adapter_model.safetensors", "missing key", kKey});
}

TEST(AdapterIo, WrongShapeNamesFileKeyAndShapes) {
  const auto dir = edited_folder("shape", [](auto& t) {
    for (auto& p : t) {
      if (p.first == kKey)
        p.second = at::zeros({128, 4});
    }
  });
  expect_load_error(dir, {dir + "/adapter_model.safetensors", kKey, "[128, 4]", "[128, 8]"});
}

TEST(AdapterIo, UnexpectedKeyIsAnError) {
  const std::string extra = "base_model.model.language_model.model.layers.0.mlp.nope.lora_A.weight";
  const auto dir = edited_folder("extra", [&](auto& t) {
    t.emplace_back(extra, at::zeros({8, 64}));
  });
  expect_load_error(dir, {"unexpected key", extra});
}

TEST(AdapterIo, BadConfigNamesFileAndKey) {
  const auto dir = test_util::peft_fixture_folder("badcfg");
  write_text_atomically(dir + "/adapter_config.json",
                        R"({"peft_type": "LORA", "r": 8, "use_dora": true})");
  expect_load_error(dir, {dir + "/adapter_config.json", "use_dora"});
  write_text_atomically(dir + "/adapter_config.json", R"J({"peft_type": "LORA", "r": 4,
    "target_modules": ".*language_model.*\\.(q_proj|k_proj|v_proj|o_proj|gate_proj|up_proj|down_proj)"})J");
  expect_load_error(dir, {"has shape [8, 64], expected [4, 64]"});
  fs::remove(dir + "/adapter_config.json");
  expect_load_error(dir, {dir + "/adapter_config.json", "missing"});
}

TEST(AdapterIo, NoWeightsFileIsAnError) {
  const auto dir = test_util::peft_fixture_folder("noweights");
  fs::remove(dir + "/adapter_model.safetensors");
  expect_load_error(dir, {dir, "adapter_model.safetensors"});
}

}  // namespace
}  // namespace motif::lora

namespace motif::lora {
namespace {

// Legacy PEFT folders carry adapter_model.bin (torch.save of a dict of tensors); torch::pickle_save
// writes the same zip-pickle format.
TEST(AdapterIo, LegacyAdapterModelBinLoads) {
  const auto dir = test_util::peft_fixture_folder("bin");
  auto f = test_util::open_fixture("hf-tiny/lora_adapter.safetensors");
  c10::Dict<std::string, at::Tensor> dict;
  for (const auto& item : f->tensors()) dict.insert(item.first, f->tensor(item.first).clone());
  const auto bytes = torch::pickle_save(c10::IValue(dict));
  std::ofstream(dir + "/adapter_model.bin", std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  fs::remove(dir + "/adapter_model.safetensors");
  auto model = test_util::load_tiny();
  auto adapter = load_adapter(dir, model);
  for (const auto& [key, value] : adapter.named_parameters()) {
    EXPECT_TRUE(torch::equal(value, f->tensor(key))) << key;
  }
}

// Keys saved against the original LLaVA model (base_model.model.model.layers...) map onto ours.
TEST(AdapterIo, OriginalLlavaKeyLayoutLoads) {
  const std::string prefix = "base_model.model.language_model.model.";
  const auto dir = edited_folder("orig", [&](auto& t) {
    for (auto& p : t) p.first = "base_model.model.model." + p.first.substr(prefix.size());
  });
  auto model = test_util::load_tiny();
  auto adapter = load_adapter(dir, model);
  auto f = test_util::open_fixture("hf-tiny/lora_adapter.safetensors");
  for (const auto& [key, value] : adapter.named_parameters()) {
    EXPECT_TRUE(torch::equal(value, f->tensor(key))) << key;
  }
}

}  // namespace
}  // namespace motif::lora
