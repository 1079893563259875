// motif merge --model M [--config C] --adapter A --out DIR [--dtype f32|bf16]
// Folds a LoRA adapter into the base weights (W + scaling·B·A, in fp32) and writes a project
// checkpoint (model.safetensors + config.json) that loads without LoRA; the adapter's projector
// (non_lora_trainables.safetensors) replaces the base projector.
#include "cli/commands.h"
#include "cli/model_options.h"
#include "common/log.h"
#include "lora/adapter_io.h"
#include "weights/checkpoint.h"

namespace motif::cli {

Action register_merge(CLI::App& app) {
  auto* cmd = app.add_subcommand("merge", "merge a LoRA adapter into the base weights");
  auto o = std::make_shared<ModelOptions>();
  auto adapter = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("--model", o->weights, "base weights (file, folder, shards, .bin)")->required();
  cmd->add_option("--config", o->config, "config.json / YAML / preset (default: beside --model)");
  cmd->add_option("--vision", o->vision, "separate CLIP checkpoint (vision_model.*)");
  cmd->add_option("--adapter", *adapter, "PEFT adapter folder")->required();
  cmd->add_option("--out", *out, "output folder")->required();
  cmd->add_option("--dtype", o->dtype, "stored dtype: f32 (default) or bf16");
  auto force = std::make_shared<bool>(false);
  add_force_flag(cmd, *force);
  return [o, adapter, out, force] {
    const OutputTarget target{*out, OutputKind::kCheckpoint, {o->weights, o->vision, o->config, *adapter}, *force};
    check_output_folder(target);  // before the model loads
    auto spec = o->spec();
    const auto stored = spec.dtype;
    spec.dtype = at::kFloat;  // merge in fp32, cast once when writing
    auto loaded = weights::load_model(spec);
    auto applied = lora::load_adapter(*adapter, loaded.model);
    const auto modules = applied.layers().size();
    applied.merge_and_unload();
    weights::save_checkpoint(
        loaded.model,
        loaded.config,
        target,
        stored,
        {{"producer", "motif merge"}, {"base", o->weights}, {"adapter", *adapter}});
    log_info("merged {} LoRA modules; wrote {}/model.safetensors and {}/config.json",
             modules,
             *out,
             *out);
  };
}

}  // namespace motif::cli
