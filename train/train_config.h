// Everything `motif train` can be told, as one validated struct read from YAML (configs/*.yaml)
// with `--set key.sub=value` overrides applied first. Unknown keys and wrong types are errors with
// file:line:col and the dotted key. The resolved config is written to <run>/config.yaml.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "data/pair_stream.h"
#include "lora/lora_config.h"
#include "processor/prompt.h"

namespace YAML {
class Node;
}

namespace motif::train {

// Every choice a config spells as a word, parsed once into these (common/enum_names.h).
enum class WeightsDtype { kF32, kBF16 };
inline constexpr EnumName<WeightsDtype> kWeightsDtypes[] = {{"f32", WeightsDtype::kF32}, {"bf16", WeightsDtype::kBF16}};
enum class ScheduleKind { kCosine, kConstant };
inline constexpr EnumName<ScheduleKind> kScheduleKinds[] = {{"cosine", ScheduleKind::kCosine},
                                                            {"constant", ScheduleKind::kConstant}};
enum class BatchMode { kPairs, kGroups };
inline constexpr EnumName<BatchMode> kBatchModes[] = {{"pairs", BatchMode::kPairs}, {"groups", BatchMode::kGroups}};
// answer: cross-entropy on the answer digit at the position predicting it (MotIF); llava: LLaVA's
// shifted mean over "▁", the digit and "</s>".
enum class LossMode { kAnswer, kLlava };
inline constexpr EnumName<LossMode> kLossModes[] = {{"answer", LossMode::kAnswer}, {"llava", LossMode::kLlava}};
enum class EvalMetric { kF1, kPrecision, kRecall, kAccuracy };
inline constexpr EnumName<EvalMetric> kEvalMetrics[] = {{"f1", EvalMetric::kF1},
                                                        {"precision", EvalMetric::kPrecision},
                                                        {"recall", EvalMetric::kRecall},
                                                        {"accuracy", EvalMetric::kAccuracy}};

struct ModelSection {
  std::string preset;        // configs/<preset>.yaml, or
  std::string config;        // a config.json / YAML path
  std::string weights;       // checkpoint; empty: random init from init_seed (generated model)
  std::string vision;        // separate CLIP checkpoint
  int64_t init_seed = 0;
  WeightsDtype dtype = WeightsDtype::kF32;  // frozen weights in memory
};

// The adapter a fresh run injects (PEFT's LoraConfig; target_modules empty: target_regex), and
// whether there is one. Defaults: r 8, alpha 16, dropout 0.05 on the LLaVA-1.5 recipe's targets.
struct LoraSection : lora::LoraConfig {
  LoraSection() {
    lora_alpha = 16;
    lora_dropout = 0.05;
    target_regex = lora::kDefaultTargetRegex;
  }
  bool enabled = true;
};

struct TrainableSection {
  bool projector = true;        // MotIF: fully trainable
  bool vision_tower = false;    // frozen in MotIF; the tiny demo may unfreeze it (README says so)
  bool language_model = false;  // base LLM weights (frozen with LoRA)
};

struct OptimSection {
  double lr = 5e-5;
  double projector_lr = 2e-5;
  double weight_decay = 0.0;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  double max_grad_norm = 1.0;  // <= 0: no clipping
};

struct ScheduleSection {
  ScheduleKind name = ScheduleKind::kCosine;
  double warmup_ratio = 0.03;
};

struct DataSection {
  std::string shards;           // folder written by `motif build-shards`
  std::string train_split = "train";
  std::string val_split = "val";
  int64_t shuffle_buffer = 1024;
  processor::SystemPrompt system_prompt = processor::SystemPrompt::kCuriousUser;
  processor::QuestionTemplate question = processor::QuestionTemplate::kMotif;
  // Cached vision features (motif cache-features): auto = use them when every shard has a cache of
  // the session's vision weights, off = always run the tower, require = error without a cache.
  data::FeatureCacheUse use_feature_cache = data::FeatureCacheUse::kAuto;
};

struct TrainSection {
  BatchMode batch_mode = BatchMode::kPairs;  // pairs: shuffled pairs; groups: one demo's prompts
                                            // share their image + prefix (model/shared_prefix.h)
  int64_t batch_size = 8;       // pairs (or groups) per optimizer step (before accumulation)
  int64_t grad_accum = 1;
  int64_t epochs = 1;
  int64_t max_steps = 0;        // > 0 overrides epochs
  uint64_t seed = 0;
  int64_t threads = 0;          // 0: all cores
  bool bf16 = false;            // frozen weights cast to bf16 (oneDNN GEMMs); trainables stay fp32
  bool bf16_lora = false;       // with bf16: the LoRA branch's products on the bf16 GEMM too (fp32
                                // masters and gradients; lora/lora_linear.h, docs/training.md#bf16-lora)
  bool gradient_checkpointing = false;
  LossMode loss = LossMode::kAnswer;
  double positive_weight = 1.0; // answer loss weight of positive pairs (1: MotIF's plain mean)
  int64_t log_every = 10;
};

struct EvalSection {
  bool enabled = true;          // false: no in-run evaluation (nor the split check before training)
  int64_t every_steps = 0;      // 0: at the end of each epoch only
  std::string split = "val";
  EvalMetric metric = EvalMetric::kF1;  // keeps the best checkpoint
  int64_t max_items = 0;        // 0: all
  int64_t batch_size = 32;
  bool shared_prefix = true;    // score each demo's pairs as one shared-prefix group (same scores)
};

struct CheckpointSection {
  int64_t every_steps = 0;      // 0: only at the end
  int64_t keep_last = 2;
};

struct TrainConfig {
  std::string source_file;      // where it came from, for messages
  ModelSection model;
  std::string tokenizer;
  LoraSection lora;
  TrainableSection trainable;
  OptimSection optim;
  ScheduleSection schedule;
  DataSection data;
  TrainSection train;
  EvalSection eval;
  CheckpointSection checkpoint;
  std::string output_dir = "runs/default";
  // paths.root: the folder relative paths in the file resolve against, itself relative to the
  // file's folder (empty: the file's folder). See resolve_config_paths.
  std::string paths_root;

  void validate() const;
};

// Reads `path`, applies overrides ("train.max_steps=20"), validates, and resolves its paths with
// resolve_config_paths (overridden keys count as given on the command line).
TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& overrides = {});
TrainConfig train_config_from_yaml(const YAML::Node& root, const std::string& file);
// The resolved config as YAML (what the run folder keeps).
std::string to_yaml(const TrainConfig& config);
// The config as a run folder records it: every path (model.config, model.weights, model.vision,
// tokenizer, data.shards, output.dir) made absolute the way the commands resolve it (shipped files
// such as configs/tokenizers/… found in the installation), so RUN/config.yaml means the same from
// any working directory. Absolute and empty paths are kept as they are.
TrainConfig with_absolute_paths(TrainConfig config);

// Where the paths of a config file point (model.config, model.weights, model.vision, tokenizer,
// data.shards, output.dir), so a config means the same from any working directory:
//   - a value given on the command line (its key, or a parent key, in `command_line_keys`:
//     --set data.shards=..., --out) resolves against the working directory, as the shell typed it;
//   - a value from the file resolves against paths.root (relative to the file's folder), else the
//     file's folder; model.config and tokenizer that exist there under neither but do under the
//     installation's shipped files (configs/tokenizers/...) come from there.
// Absolute, empty and "-" values are kept. The result is absolute and lexically normal.
void resolve_config_paths(TrainConfig& config, const std::string& config_file,
                          const std::vector<std::string>& command_line_keys);

// The keys of "key=value" overrides ("data.shards=x" -> "data.shards").
std::vector<std::string> override_keys(const std::vector<std::string>& overrides);

}  // namespace motif::train
