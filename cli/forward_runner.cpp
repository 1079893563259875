#include "cli/forward_runner.h"

#include <torch/torch.h>

#include "common/error.h"
#include "common/log.h"
#include "model/safetensors.h"

namespace motif::cli {

void run_forward(const model::ModelSpec& spec, const ForwardArgs& args) {
  if (!args.adapter.empty() || args.grads) {
    throw ConfigError("forward: --adapter/--grads need the LoRA module (not built yet)");
  }
  auto loaded = model::load_model(spec);
  auto in_file = model::SafetensorsFile::open(args.inputs);
  auto need = [&](const char* name) {
    if (!in_file->contains(name)) {
      throw DataError(fmt::format("{}: missing tensor \"{}\" (expected input_ids, attention_mask, "
                                  "pixel_values and optionally labels)",
                                  args.inputs, name));
    }
    return in_file->tensor(name);
  };
  model::LlavaInputs in;
  in.input_ids = need("input_ids").to(at::kLong);
  in.attention_mask = need("attention_mask").to(at::kLong);
  in.pixel_values = need("pixel_values").to(at::kFloat);
  if (in_file->contains("labels")) in.labels = in_file->tensor("labels").to(at::kLong);
  at::NoGradGuard no_grad;
  auto out = loaded.model->forward(in, {});
  std::vector<std::pair<std::string, at::Tensor>> tensors = {
      {"logits", out.logits.to(at::kFloat)},
      {"image_features", out.image_features.to(at::kFloat)},
      {"vision_selected_features", out.vision_features.to(at::kFloat)},
  };
  if (out.loss.defined()) tensors.emplace_back("loss", out.loss.to(at::kFloat));
  model::write_safetensors(args.out, tensors, {{"producer", "motif forward"}});
  log_info("wrote {} (logits {}{})", args.out, model::shape_str(out.logits.sizes()),
           out.loss.defined() ? fmt::format(", loss {:.6f}", out.loss.item<double>()) : "");
}

}  // namespace motif::cli
