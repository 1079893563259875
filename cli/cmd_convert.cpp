// motif convert --in SRC [--vision CLIP_SRC] [--config CONFIG] --out DIR --dtype bf16|f32
// Any supported layout in, one project checkpoint out (model.safetensors + config.json).
#include "cli/commands.h"
#include "cli/model_options.h"
#include "common/log.h"
#include "weights/checkpoint.h"

namespace motif::cli {

Action register_convert(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "convert LLaVA-1.5 weights into a project checkpoint");
  auto o = std::make_shared<ModelOptions>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("--in", o->weights, "source weights (file, folder, shards, .bin)")->required();
  cmd->add_option("--vision", o->vision, "separate CLIP checkpoint (vision_model.*)");
  cmd->add_option("--config", o->config, "config.json / YAML / preset (default: beside --in)");
  cmd->add_option("--out", *out, "output folder")->required();
  cmd->add_option("--dtype", o->dtype, "stored dtype: bf16 or f32")->required();
  auto force = std::make_shared<bool>(false);
  add_force_flag(cmd, *force);
  return [o, out, force] {
    const OutputTarget target{*out, OutputKind::kCheckpoint, {o->weights, o->vision, o->config}, *force};
    check_output_folder(target);  // before the model loads
    auto spec = o->spec();
    const auto stored = spec.dtype;
    // Every tensor stays as the file holds it (mapped, not copied) and is cast as it is written,
    // its pages handed back afterwards: memory holds about one tensor, not the model.
    spec.keep_stored_dtype = true;
    auto loaded = weights::load_model(spec);
    log_info("loaded {} tensors ({}), skipped {} unused", loaded.report.loaded,
             weights::layout_name(loaded.report.layout), loaded.report.skipped.size());
    weights::SaveOptions save;
    save.dtype = stored;
    save.metadata = {{"producer", "motif convert"}, {"source", o->weights}};
    save.drop_mapped_pages = true;
    weights::save_checkpoint(loaded.model, loaded.config, target, save);
    log_info("wrote {}/model.safetensors and {}/config.json", *out, *out);
  };
}

}  // namespace motif::cli
