// Every YAML under configs/ loads through the loader its kind uses: run configs (a `model:` key)
// with load_train_config plus the model they name, bench configs with load_bench_config (the run
// part and the `bench:` settings), model presets with load_config, ablation sweeps with
// load_sweep_config. A typo in a shipped config fails here, not in a user's first run.
#include <gmock/gmock.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_config.h"
#include "model/config.h"
#include "sweep/sweep_config.h"
#include "tests/support/test_support.h"
#include "train/train_config.h"

namespace motif::train {
namespace {
namespace fs = std::filesystem;

std::vector<fs::path> yaml_files_under(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") files.push_back(e.path());
  }
  return files;
}

// A run config's model, as `motif` resolves it from the repository root.
model::LlavaConfig model_of(const TrainConfig& c) {
  if (!c.model.config.empty()) {
    const fs::path p(c.model.config);
    return model::load_config(p.is_absolute() ? p.string() : (fs::path(test::repo_root()) / p).string());
  }
  return model::load_config(c.model.preset);
}

TEST(ShippedConfigs, EveryOneLoads) {
  const fs::path configs = fs::path(test::repo_root()) / "configs";
  int run = 0, benches = 0, models = 0, sweeps = 0;
  for (const auto& file : yaml_files_under(configs)) {
    SCOPED_TRACE(file.string());
    const auto kind = file.parent_path().filename().string();
    if (kind == "ablations") {
      EXPECT_NO_THROW(sweep::load_sweep_config(file.string()));
      ++sweeps;
    } else if (kind == "bench") {
      const auto b = bench::load_bench_config(file.string());
      EXPECT_NO_THROW(model_of(b.run).validate());
      ++benches;
    } else if (YAML::LoadFile(file.string())["model"]) {
      const auto c = load_train_config(file.string());
      // A config over real weights takes its architecture from the checkpoint (not shipped).
      if (c.model.config.empty() && c.model.preset.empty()) {
        EXPECT_FALSE(c.model.weights.empty());
      } else {
        EXPECT_NO_THROW(model_of(c).validate());
      }
      ++run;
    } else {
      EXPECT_NO_THROW(model::load_config(file.string()).validate());
      ++models;
    }
  }
  EXPECT_GE(run, 4);      // tiny, small, demo, motif-llava-1.5-7b
  EXPECT_GE(benches, 3);  // configs/bench/*
  EXPECT_GE(models, 6);   // configs/models/*, llava-1.5-7b
  EXPECT_GE(sweeps, 4);   // configs/ablations/*
}

// The 7B-width bench: LLaVA-1.5-7B's widths and full tower with 4 decoder layers, on the MotIF
// recipe's LoRA and precision.
TEST(ShippedConfigs, SevenBWidthBenchIsTheRecipeOnFourLayers) {
  const auto c = bench::load_bench_config(test::repo_root() + "/configs/bench/7b-4layers.yaml").run;
  const auto recipe = load_train_config(test::repo_root() + "/configs/motif-llava-1.5-7b.yaml");
  const auto m = model_of(c);
  const auto full = model::load_config("llava-1.5-7b");
  EXPECT_EQ(m.text.num_hidden_layers, 4);
  EXPECT_EQ(m.text.hidden_size, full.text.hidden_size);
  EXPECT_EQ(m.text.intermediate_size, full.text.intermediate_size);
  EXPECT_EQ(m.text.num_attention_heads, full.text.num_attention_heads);
  EXPECT_EQ(m.text.vocab_size, full.text.vocab_size);
  EXPECT_EQ(m.vision.num_hidden_layers, full.vision.num_hidden_layers);
  EXPECT_EQ(m.vision.hidden_size, full.vision.hidden_size);
  EXPECT_EQ(m.image_tokens(), full.image_tokens());
  EXPECT_EQ(c.lora.r, recipe.lora.r);
  EXPECT_DOUBLE_EQ(c.lora.lora_alpha, recipe.lora.lora_alpha);
  EXPECT_EQ(c.train.bf16, recipe.train.bf16);
  EXPECT_EQ(c.train.gradient_checkpointing, recipe.train.gradient_checkpointing);
}

}  // namespace
}  // namespace motif::train
