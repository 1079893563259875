#include "train/train_config.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <sstream>

#include "common/error.h"
#include "common/install_paths.h"
#include "common/yaml_reader.h"
#include "kernels/threads.h"

namespace motif::train {
namespace fs = std::filesystem;

namespace {

// Every path of a config, with its dotted key and whether it may be a shipped file (configs/...).
template <typename F>
void for_each_path(TrainConfig& c, F&& f) {
  f(c.model.config, "model.config", true);
  f(c.model.weights, "model.weights", false);
  f(c.model.vision, "model.vision", false);
  f(c.tokenizer, "tokenizer", true);
  f(c.data.shards, "data.shards", false);
  f(c.output_dir, "output.dir", false);
}

}  // namespace

void TrainConfig::validate() const {
  auto need = [&](bool ok, const std::string& key, const std::string& what) {
    if (!ok) throw ConfigError(fmt::format("{}: {}: {}", source_file, key, what));
  };
  need(!model.preset.empty() || !model.config.empty() || !model.weights.empty(), "model",
       "give model.preset, model.config or model.weights");
  need(!tokenizer.empty(), "tokenizer", "path of a SentencePiece tokenizer.model is required");
  need(lora.r > 0, "lora.r", "must be positive");
  need(lora.lora_dropout >= 0 && lora.lora_dropout < 1, "lora.dropout", "must be in [0, 1)");
  need(optim.lr > 0 && optim.projector_lr >= 0, "optim.lr", "learning rates must be positive");
  need(optim.weight_decay >= 0, "optim.weight_decay", "must be >= 0");
  need(schedule.warmup_ratio >= 0 && schedule.warmup_ratio < 1, "schedule.warmup_ratio", "must be in [0, 1)");
  need(train.batch_mode == BatchMode::kPairs || train.loss == LossMode::kAnswer, "train.batch_mode",
       "groups train the answer loss only (set train.loss: answer)");
  need(train.batch_size > 0, "train.batch_size", "must be positive");
  need(train.grad_accum > 0, "train.grad_accum", "must be positive");
  need(train.epochs >= 0, "train.epochs", "must be >= 0");
  need(train.max_steps >= 0, "train.max_steps", "must be >= 0 (0: run the epochs)");
  need(train.epochs > 0 || train.max_steps > 0, "train.epochs", "give epochs > 0 or max_steps > 0");
  need(train.threads >= 0 && train.threads <= kMaxThreads, "train.threads",
       fmt::format("must be in [0, {}] (0: all cores)", kMaxThreads));
  need(lora.lora_alpha > 0, "lora.alpha", "must be positive");
  need(eval.batch_size > 0, "eval.batch_size", "must be positive");
  need(!eval.enabled || !eval.split.empty(), "eval.split", "must name a split (or set eval.enabled: false)");
  need(eval.max_items >= 0, "eval.max_items", "must be >= 0 (0: all pairs)");
  need(eval.every_steps >= 0, "eval.every_steps", "must be >= 0 (0: only at the end)");
  need(checkpoint.every_steps >= 0, "checkpoint.every_steps", "must be >= 0 (0: only at the end)");
  need(!train.bf16_lora || train.bf16, "train.bf16_lora",
       "needs train.bf16: true (the LoRA branch joins the bf16 frozen weights on the bf16 GEMM)");
  need(train.positive_weight > 0, "train.positive_weight", "must be positive");
  need(train.positive_weight == 1.0 || train.loss == LossMode::kAnswer, "train.positive_weight",
       "only applies to the answer loss");
  need(checkpoint.keep_last >= 1, "checkpoint.keep_last", "must be >= 1");
  need(lora.enabled || trainable.projector || trainable.vision_tower || trainable.language_model,
       "trainable", "nothing would train");
}

TrainConfig train_config_from_yaml(const YAML::Node& root, const std::string& file) {
  TrainConfig c;
  c.source_file = file;
  YamlReader top(root, file, "");
  if (auto n = top.child("model")) {
    YamlReader r(n, file, "model.");
    r.get("preset", c.model.preset);
    r.get("config", c.model.config);
    r.get("weights", c.model.weights);
    r.get("vision", c.model.vision);
    r.get("init_seed", c.model.init_seed);
    r.get_enum("dtype", c.model.dtype, kWeightsDtypes);
    r.reject_unknown();
  }
  top.get("tokenizer", c.tokenizer);
  if (auto n = top.child("paths")) {
    YamlReader r(n, file, "paths.");
    r.get("root", c.paths_root);
    r.reject_unknown();
  }
  if (auto n = top.child("lora")) {
    YamlReader r(n, file, "lora.");
    r.get("enabled", c.lora.enabled);
    r.get("r", c.lora.r);
    r.get("alpha", c.lora.lora_alpha);
    r.get("dropout", c.lora.lora_dropout);
    r.get("use_rslora", c.lora.use_rslora);
    r.get("target_modules", c.lora.target_modules);
    r.get("target_regex", c.lora.target_regex);
    r.reject_unknown();
  }
  if (auto n = top.child("trainable")) {
    YamlReader r(n, file, "trainable.");
    r.get("projector", c.trainable.projector);
    r.get("vision_tower", c.trainable.vision_tower);
    r.get("language_model", c.trainable.language_model);
    r.reject_unknown();
  }
  if (auto n = top.child("optim")) {
    YamlReader r(n, file, "optim.");
    r.get("lr", c.optim.lr);
    r.get("projector_lr", c.optim.projector_lr);
    r.get("weight_decay", c.optim.weight_decay);
    r.get("beta1", c.optim.beta1);
    r.get("beta2", c.optim.beta2);
    r.get("eps", c.optim.eps);
    r.get("max_grad_norm", c.optim.max_grad_norm);
    r.reject_unknown();
  }
  if (auto n = top.child("schedule")) {
    YamlReader r(n, file, "schedule.");
    r.get_enum("name", c.schedule.name, kScheduleKinds);
    r.get("warmup_ratio", c.schedule.warmup_ratio);
    r.reject_unknown();
  }
  if (auto n = top.child("data")) {
    YamlReader r(n, file, "data.");
    r.get("shards", c.data.shards);
    r.get("train_split", c.data.train_split);
    r.get("val_split", c.data.val_split);
    r.get("shuffle_buffer", c.data.shuffle_buffer);
    r.get_enum("system_prompt", c.data.system_prompt, processor::kSystemPrompts);
    r.get_enum("question", c.data.question, processor::kQuestionTemplates);
    r.get_enum("use_feature_cache", c.data.use_feature_cache, data::kFeatureCacheUses);
    r.reject_unknown();
  }
  if (auto n = top.child("train")) {
    YamlReader r(n, file, "train.");
    r.get_enum("batch_mode", c.train.batch_mode, kBatchModes);
    r.get("batch_size", c.train.batch_size);
    r.get("grad_accum", c.train.grad_accum);
    r.get("epochs", c.train.epochs);
    r.get("max_steps", c.train.max_steps);
    r.get("seed", c.train.seed);
    r.get("threads", c.train.threads);
    r.get("bf16", c.train.bf16);
    r.get("bf16_lora", c.train.bf16_lora);
    r.get("gradient_checkpointing", c.train.gradient_checkpointing);
    r.get_enum("loss", c.train.loss, kLossModes);
    r.get("positive_weight", c.train.positive_weight);
    r.get("log_every", c.train.log_every);
    r.reject_unknown();
  }
  if (auto n = top.child("eval")) {
    YamlReader r(n, file, "eval.");
    r.get("enabled", c.eval.enabled);
    r.get("every_steps", c.eval.every_steps);
    r.get("split", c.eval.split);
    r.get_enum("metric", c.eval.metric, kEvalMetrics);
    r.get("max_items", c.eval.max_items);
    r.get("batch_size", c.eval.batch_size);
    r.get("shared_prefix", c.eval.shared_prefix);
    r.reject_unknown();
  }
  if (auto n = top.child("checkpoint")) {
    YamlReader r(n, file, "checkpoint.");
    r.get("every_steps", c.checkpoint.every_steps);
    r.get("keep_last", c.checkpoint.keep_last);
    r.reject_unknown();
  }
  top.child("bench");  // `motif bench`'s settings (bench/bench_config.h), not the run's
  if (auto n = top.child("output")) {
    YamlReader r(n, file, "output.");
    r.get("dir", c.output_dir);
    r.reject_unknown();
  }
  top.reject_unknown();
  c.validate();
  return c;
}

TrainConfig load_train_config(const std::string& path, const std::vector<std::string>& overrides) {
  YAML::Node root = load_yaml_file(path, "training config");
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  for (const auto& o : overrides) apply_yaml_override(root, o);
  auto c = train_config_from_yaml(root, path);
  resolve_config_paths(c, resolve_shipped(path), override_keys(overrides));
  return c;
}

std::vector<std::string> override_keys(const std::vector<std::string>& overrides) {
  std::vector<std::string> keys;
  for (const auto& o : overrides) keys.push_back(o.substr(0, o.find('=')));
  return keys;
}

void resolve_config_paths(TrainConfig& c, const std::string& config_file,
                          const std::vector<std::string>& command_line_keys) {
  const fs::path file_dir = fs::absolute(config_file).parent_path();
  const fs::path root = c.paths_root.empty() ? file_dir : (file_dir / c.paths_root).lexically_normal();
  auto from_command_line = [&](const std::string& key) {
    for (const auto& k : command_line_keys) {
      if (k == key || (key.size() > k.size() && key.compare(0, k.size() + 1, k + ".") == 0)) return true;
    }
    return false;
  };
  auto resolve = [&](std::string& path, const std::string& key, bool shipped) {
    if (path.empty() || path == "-" || fs::path(path).is_absolute()) return;
    if (from_command_line(key)) {
      path = fs::absolute(path).lexically_normal().string();
      return;
    }
    const fs::path under_root = (root / path).lexically_normal();
    if (shipped && !fs::exists(under_root) && fs::exists(shipped_root() / path)) {
      path = (shipped_root() / path).lexically_normal().string();
      return;
    }
    path = under_root.string();
  };
  for_each_path(c, [&](std::string& path, const char* key, bool shipped) {
    // model.config may name a preset ("tiny"), not a file: left for model::load_config to find.
    const fs::path p(path);
    if (key == std::string("model.config") && !p.has_parent_path() && !p.has_extension()) return;
    resolve(path, key, shipped);
  });
}

std::string to_yaml(const TrainConfig& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "model" << YAML::Value << YAML::BeginMap << YAML::Key << "preset" << YAML::Value
    << c.model.preset << YAML::Key << "config" << YAML::Value << c.model.config << YAML::Key << "weights"
    << YAML::Value << c.model.weights << YAML::Key << "vision" << YAML::Value << c.model.vision
    << YAML::Key << "init_seed" << YAML::Value << c.model.init_seed << YAML::Key << "dtype"
    << YAML::Value << enum_name(c.model.dtype, kWeightsDtypes) << YAML::EndMap;
  e << YAML::Key << "tokenizer" << YAML::Value << c.tokenizer;
  e << YAML::Key << "lora" << YAML::Value << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value
    << c.lora.enabled << YAML::Key << "r" << YAML::Value << c.lora.r << YAML::Key << "alpha" << YAML::Value
    << c.lora.lora_alpha << YAML::Key << "dropout" << YAML::Value << c.lora.lora_dropout << YAML::Key << "use_rslora"
    << YAML::Value << c.lora.use_rslora << YAML::Key << "target_modules" << YAML::Value << YAML::Flow
    << c.lora.target_modules << YAML::Key << "target_regex" << YAML::Value << c.lora.target_regex
    << YAML::EndMap;
  e << YAML::Key << "trainable" << YAML::Value << YAML::BeginMap << YAML::Key << "projector" << YAML::Value
    << c.trainable.projector << YAML::Key << "vision_tower" << YAML::Value << c.trainable.vision_tower
    << YAML::Key << "language_model" << YAML::Value << c.trainable.language_model << YAML::EndMap;
  e << YAML::Key << "optim" << YAML::Value << YAML::BeginMap << YAML::Key << "lr" << YAML::Value << c.optim.lr
    << YAML::Key << "projector_lr" << YAML::Value << c.optim.projector_lr << YAML::Key << "weight_decay"
    << YAML::Value << c.optim.weight_decay << YAML::Key << "beta1" << YAML::Value << c.optim.beta1
    << YAML::Key << "beta2" << YAML::Value << c.optim.beta2 << YAML::Key << "eps" << YAML::Value << c.optim.eps
    << YAML::Key << "max_grad_norm" << YAML::Value << c.optim.max_grad_norm << YAML::EndMap;
  e << YAML::Key << "schedule" << YAML::Value << YAML::BeginMap << YAML::Key << "name" << YAML::Value
    << enum_name(c.schedule.name, kScheduleKinds) << YAML::Key << "warmup_ratio" << YAML::Value << c.schedule.warmup_ratio << YAML::EndMap;
  e << YAML::Key << "data" << YAML::Value << YAML::BeginMap << YAML::Key << "shards" << YAML::Value
    << c.data.shards << YAML::Key << "train_split" << YAML::Value << c.data.train_split << YAML::Key
    << "val_split" << YAML::Value << c.data.val_split << YAML::Key << "shuffle_buffer" << YAML::Value
    << c.data.shuffle_buffer << YAML::Key << "system_prompt" << YAML::Value
    << enum_name(c.data.system_prompt, processor::kSystemPrompts) << YAML::Key << "question" << YAML::Value
    << enum_name(c.data.question, processor::kQuestionTemplates) << YAML::Key << "use_feature_cache" << YAML::Value
    << enum_name(c.data.use_feature_cache, data::kFeatureCacheUses) << YAML::EndMap;
  e << YAML::Key << "train" << YAML::Value << YAML::BeginMap << YAML::Key << "batch_mode" << YAML::Value
    << enum_name(c.train.batch_mode, kBatchModes) << YAML::Key << "batch_size" << YAML::Value
    << c.train.batch_size << YAML::Key << "grad_accum" << YAML::Value << c.train.grad_accum << YAML::Key
    << "epochs" << YAML::Value << c.train.epochs << YAML::Key << "max_steps" << YAML::Value << c.train.max_steps
    << YAML::Key << "seed" << YAML::Value << c.train.seed << YAML::Key << "threads" << YAML::Value
    << c.train.threads << YAML::Key << "bf16" << YAML::Value << c.train.bf16 << YAML::Key << "bf16_lora"
    << YAML::Value << c.train.bf16_lora << YAML::Key
    << "gradient_checkpointing" << YAML::Value << c.train.gradient_checkpointing << YAML::Key << "loss"
    << YAML::Value << enum_name(c.train.loss, kLossModes) << YAML::Key << "positive_weight" << YAML::Value << c.train.positive_weight << YAML::Key << "log_every" << YAML::Value << c.train.log_every
    << YAML::EndMap;
  e << YAML::Key << "eval" << YAML::Value << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value
    << c.eval.enabled << YAML::Key << "every_steps" << YAML::Value
    << c.eval.every_steps << YAML::Key << "split" << YAML::Value << c.eval.split << YAML::Key << "metric"
    << YAML::Value << enum_name(c.eval.metric, kEvalMetrics) << YAML::Key << "max_items" << YAML::Value << c.eval.max_items
    << YAML::Key << "batch_size" << YAML::Value << c.eval.batch_size << YAML::Key << "shared_prefix"
    << YAML::Value << c.eval.shared_prefix << YAML::EndMap;
  e << YAML::Key << "checkpoint" << YAML::Value << YAML::BeginMap << YAML::Key << "every_steps" << YAML::Value
    << c.checkpoint.every_steps << YAML::Key << "keep_last" << YAML::Value << c.checkpoint.keep_last
    << YAML::EndMap;
  e << YAML::Key << "output" << YAML::Value << YAML::BeginMap << YAML::Key << "dir" << YAML::Value
    << c.output_dir << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

TrainConfig with_absolute_paths(TrainConfig c) {
  for_each_path(c, [](std::string& path, const char*, bool shipped) {
    if (path.empty() || path == "-") return;  // "-": no shards (a session that only scores)
    path = fs::absolute(shipped ? resolve_shipped(path) : path).string();
  });
  return c;
}

}  // namespace motif::train
