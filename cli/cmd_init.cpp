// motif init --config CONFIG --out DIR [--dtype bf16|f32] [--seed N] [--shard-size 5GB] [--force]
// A randomly initialised checkpoint laid out as llava-hf's releases are (weights/random_checkpoint.h):
// the full-size stand-in for weights that cannot be downloaded here, and a model for any preset.
#include "cli/commands.h"
#include "cli/model_options.h"
#include "common/byte_size.h"
#include "common/log.h"
#include "weights/random_checkpoint.h"

namespace motif::cli {

Action register_init(CLI::App& app) {
  auto* cmd = app.add_subcommand("init", "write a randomly initialised LLaVA-1.5 checkpoint (llava-hf layout)");
  struct Options {
    std::string config, out, dtype = "bf16", shard_size = "5GB";
    uint64_t seed = 0;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--config", o->config, "model config: preset name, YAML or config.json")->required();
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--dtype", o->dtype, "stored dtype: bf16 (default) or f32");
  cmd->add_option("--seed", o->seed, "initialisation seed (default 0)");
  cmd->add_option("--shard-size", o->shard_size, "largest shard, HF's max_shard_size (default 5GB)");
  add_force_flag(cmd, o->force);
  return [o] {
    const OutputTarget target{o->out, OutputKind::kCheckpoint, {o->config}, o->force};
    check_output_folder(target);
    weights::RandomCheckpointOptions options;
    options.dtype = parse_dtype(o->dtype);
    options.seed = o->seed;
    options.shard_bytes = parse_byte_size(o->shard_size, "--shard-size");
    const auto config = weights::resolve_config({"", o->config, "", at::kFloat});
    const auto summary = weights::write_random_checkpoint(config, target, options);
    log_info("wrote {}: {} parameters in {} file{} + config.json", o->out, summary.parameters, summary.files.size(),
             summary.files.size() == 1 ? "" : "s");
  };
}

}  // namespace motif::cli
