// Everything `motif train` can be told, as one validated struct read from YAML (configs/*.yaml)
// with `--set key.sub=value` overrides applied first. Unknown keys and wrong types are errors with
// file:line:col and the dotted key. The resolved config is written to <run>/config.yaml.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace motif::train {

struct ModelSection {
  std::string preset;        // configs/<preset>.yaml, or
  std::string config;        // a config.json / YAML path
  std::string weights;       // checkpoint; empty: random init from init_seed (generated model)
  std::string vision;        // separate CLIP checkpoint
  int64_t init_seed = 0;
  std::string dtype = "f32";  // frozen weights in memory: f32 or bf16
};

struct LoraSection {
  bool enabled = true;
  int64_t r = 8;
  double alpha = 16;
  double dropout = 0.05;
  bool use_rslora = false;
  std::vector<std::string> target_modules;  // PEFT list semantics; empty: use target_regex
  std::string target_regex = R"(.*language_model.*\.(q_proj|k_proj|v_proj|o_proj|gate_proj|up_proj|down_proj))";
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
  std::string name = "cosine";  // cosine | constant
  double warmup_ratio = 0.03;
};

struct DataSection {
  std::string shards;           // folder written by `motif build-shards`
  std::string train_split = "train";
  std::string val_split = "val";
  int64_t shuffle_buffer = 1024;
  std::string system_prompt = "curious_user";  // curious_user | curious_human
  std::string question = "motif";              // motif | fixture
  // Cached vision features (motif cache-features): auto = use them when every shard has a cache of
  // this session's vision weights, off = always run the tower, require = error without a cache.
  std::string use_feature_cache = "auto";
};

struct TrainSection {
  std::string batch_mode = "pairs";  // pairs: shuffled pairs; groups: one demo's prompts share
                                     // their image + prefix (model/shared_prefix.h)
  int64_t batch_size = 8;       // pairs (or groups) per optimizer step (before accumulation)
  int64_t grad_accum = 1;
  int64_t epochs = 1;
  int64_t max_steps = 0;        // > 0 overrides epochs
  uint64_t seed = 0;
  int64_t threads = 0;          // 0: all cores
  bool bf16 = false;            // frozen weights cast to bf16 (oneDNN GEMMs); trainables stay fp32
  bool gradient_checkpointing = false;
  std::string loss = "answer";  // answer: CE on the digit; llava: "▁", digit, </s>
  double positive_weight = 1.0; // answer loss weight of positive pairs (1: MotIF's plain mean)
  int64_t log_every = 10;
};

struct EvalSection {
  int64_t every_steps = 0;      // 0: at the end of each epoch only
  std::string split = "val";
  std::string metric = "f1";    // f1 | precision | recall | accuracy: keeps the best checkpoint
  int64_t max_items = 0;        // 0: all
  int64_t batch_size = 32;
  bool shared_prefix = true;    // score each demo's pairs as one shared-prefix group (same scores)
};

// `motif bench` (configs/bench/*.yaml): synthetic prompts of fixed shape; ignored by training.
struct BenchSection {
  int64_t batch = 8;                 // plain mode: prompts per step, each with its own image
  int64_t groups = 1;                // group mode: images per step, `group` prompts each
  int64_t group = 11;                // prompts per image (1 positive + 10 negatives)
  int64_t prefix_tokens = 24;        // text tokens a group's prompts share (system, question start)
  int64_t continuation_tokens = 36;  // text tokens per prompt after the shared part
  int64_t steps = 10;                // measured steps
  int64_t warmup = 2;                // steps run before measuring
  double peak_seconds = 0.6;         // GEMM peak: timed window per matrix size (fp32 and bf16)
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
  BenchSection bench;
  std::string output_dir = "runs/default";

  void validate() const;
};

// Reads `path`, applies overrides ("train.max_steps=20"), validates.
TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& overrides = {});
TrainConfig train_config_from_yaml(const YAML::Node& root, const std::string& file);
// The resolved config as YAML (what the run folder keeps).
std::string to_yaml(const TrainConfig& config);

}  // namespace motif::train
