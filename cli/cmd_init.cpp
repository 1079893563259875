// motif init --config CONFIG --out DIR [--dtype bf16|f32] [--seed N] [--layout llava-hf|original]
//            [--shard-size 5GB] [--force]
// A randomly initialised checkpoint laid out as a real release is (weights/random_checkpoint.h):
// the full-size stand-in for weights that cannot be downloaded here, and a model for any preset.
#include "cli/commands.h"
#include "cli/model_options.h"
#include "common/byte_size.h"
#include "common/log.h"
#include "weights/random_checkpoint.h"

namespace motif::cli {

Action register_init(CLI::App& app) {
  auto* cmd = app.add_subcommand("init", "write a randomly initialised LLaVA-1.5 checkpoint (llava-hf or original layout)");
  struct Options {
    std::string config, out, dtype = "bf16", shard_size = "5GB", layout = "llava-hf";
    uint64_t seed = 0;
    bool force = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--config", o->config, "model config: preset name, YAML or config.json")->required();
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--dtype", o->dtype, "stored dtype: bf16 (default) or f32");
  cmd->add_option("--seed", o->seed, "initialisation seed (default 0)");
  cmd->add_option("--layout", o->layout,
                  "llava-hf (llava-hf/llava-1.5-7b-hf, default) or original (liuhaotian's names + a CLIP file)");
  cmd->add_option("--shard-size", o->shard_size, "largest shard, HF's max_shard_size (default 5GB)");
  add_force_flag(cmd, o->force);
  return [o] {
    const OutputTarget target{o->out, OutputKind::kCheckpoint, {o->config}, o->force};
    check_output_folder(target);
    weights::RandomCheckpointOptions options;
    options.layout = weights::parse_release_layout(o->layout, "--layout");
    options.dtype = parse_dtype(o->dtype);
    options.seed = o->seed;
    options.shard_bytes = parse_byte_size(o->shard_size, "--shard-size");
    const auto config = weights::resolve_config({"", o->config, "", at::kFloat});
    const auto summary = weights::write_random_checkpoint(config, target, options);
    log_info("wrote {}: {} parameters in {} file{} + config.json", o->out, summary.parameters, summary.files.size(),
             summary.files.size() == 1 ? "" : "s");
    if (options.layout == weights::ReleaseLayout::kOriginal) {
      log_info("read it as liuhaotian's release is read: motif convert --in {0} --vision {0}/{1} --config {2} ...",
               o->out, weights::kSeparateVisionFile, o->config);
    }
  };
}

}  // namespace motif::cli
