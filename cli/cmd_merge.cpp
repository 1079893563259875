// motif merge --model M [--config C] --adapter A --out DIR [--dtype f32|bf16]
// Folds a LoRA adapter into the base weights (W + scaling·B·A, in fp32), tensor by tensor, and
// writes a project checkpoint (model.safetensors + config.json) that loads without LoRA; the
// adapter's projector (non_lora_trainables.safetensors) replaces the base projector.
#include <torch/torch.h>

#include <map>
#include <memory>

#include "cli/commands.h"
#include "cli/model_options.h"
#include "common/log.h"
#include "lora/adapter_io.h"
#include "lora/lora_linear.h"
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
    // The base stays as its file holds it (mapped, not copied); each weight with a LoRA delta is
    // merged in fp32 as it is written (W + scaling·B·A, cast once to the stored dtype) and every
    // tensor's pages are handed back once written: memory holds the adapter and about one tensor.
    spec.keep_stored_dtype = true;
    auto loaded = weights::load_model(spec);
    {
      at::NoGradGuard no_grad;  // the adapter's trained projector reaches an f32 output unrounded
      for (auto& p : loaded.model->multi_modal_projector->parameters()) p.set_data(p.to(at::kFloat));
    }
    auto applied = lora::load_adapter(*adapter, loaded.model);
    std::map<std::string, std::shared_ptr<lora::LoraDelta>> deltas;  // "<module>.weight" → delta
    for (const auto& layer : applied.layers()) deltas.emplace(layer.module + ".weight", layer.delta);
    applied.unload();  // the model's parameters are the base's again; the deltas stay here
    weights::SaveOptions save;
    save.dtype = stored;
    save.metadata = {{"producer", "motif merge"}, {"base", o->weights}, {"adapter", *adapter}};
    save.drop_mapped_pages = true;
    save.transform = [&deltas](const std::string& name, const at::Tensor& value) {
      const auto it = deltas.find(name);
      return it == deltas.end() ? value : value.to(at::kFloat) + it->second->delta_weight();
    };
    weights::save_checkpoint(loaded.model, loaded.config, target, save);
    log_info("merged {} LoRA modules; wrote {}/model.safetensors and {}/config.json", deltas.size(), *out, *out);
  };
}

}  // namespace motif::cli
