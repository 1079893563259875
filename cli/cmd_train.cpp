// motif train --config FILE [--set k=v ...] [--out RUN] [--resume RUN]
#include "cli/commands.h"
#include "common/error.h"
#include "eval/in_run_evaluator.h"
#include "train/trainer.h"

namespace motif::cli {

Action register_train(CLI::App& app) {
  auto* cmd = app.add_subcommand("train", "fine-tune LoRA + projector on HDF5 shards");
  struct Args {
    std::string config, out, resume;
    std::vector<std::string> sets;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--config", a->config, "training YAML (configs/tiny.yaml, ...)");
  cmd->add_option("--set", a->sets, "override a key: --set train.max_steps=20 (repeatable)");
  cmd->add_option("--out", a->out, "run folder (default: output.dir of the config)");
  cmd->add_option("--resume", a->resume, "continue the run in this folder from its newest checkpoint");
  return [a] {
    if (!a->resume.empty()) {
      train::resume_training(a->resume, eval::shard_evaluator());
      return;
    }
    if (a->config.empty()) throw ConfigError("train: give --config FILE (or --resume RUN)");
    auto overrides = a->sets;
    if (!a->out.empty()) overrides.push_back("output.dir=" + a->out);
    train::run_training(train::load_train_config(a->config, overrides), eval::shard_evaluator());
  };
}

}  // namespace motif::cli
