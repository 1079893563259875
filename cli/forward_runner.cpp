#include "cli/forward_runner.h"

#include <optional>

#include <torch/torch.h>

#include "common/error.h"
#include "common/log.h"
#include "lora/adapter_io.h"
#include "lora/inject.h"
#include "weights/safetensors.h"

namespace motif::cli {
namespace {

model::LlavaInputs read_inputs(const std::string& path) {
  auto in_file = weights::SafetensorsFile::open(path);
  auto need = [&](const char* name) {
    if (!in_file->contains(name)) {
      throw DataError(
          fmt::format("{}: missing tensor \"{}\" (expected input_ids, attention_mask, "
                      "pixel_values and optionally labels)",
                      path,
                      name));
    }
    return in_file->tensor(name);
  };
  model::LlavaInputs in;
  in.input_ids = need("input_ids").to(at::kLong);
  in.attention_mask = need("attention_mask").to(at::kLong);
  in.pixel_values = need("pixel_values").to(at::kFloat);
  if (in_file->contains("labels"))
    in.labels = in_file->tensor("labels").to(at::kLong);
  return in;
}

}  // namespace

void run_forward(const weights::ModelSpec& spec, const ForwardArgs& args) {
  if (args.grads && args.adapter.empty()) {
    throw ConfigError("forward: --grads needs --adapter (only LoRA + projector are trainable)");
  }
  auto loaded = weights::load_model(spec);
  auto in = read_inputs(args.inputs);
  if (args.grads && !in.labels.defined()) {
    throw DataError(fmt::format("{}: --grads needs a \"labels\" tensor for the loss", args.inputs));
  }
  std::optional<lora::Adapter> adapter;
  if (!args.adapter.empty())
    adapter = lora::load_adapter(args.adapter, loaded.model);

  // The model stays in eval mode, so LoRA dropout is off and --grads is deterministic.
  std::vector<std::pair<std::string, at::Tensor>> trainable;
  if (args.grads)
    trainable = lora::named_trainable_parameters(loaded.model, *adapter);
  std::optional<at::NoGradGuard> no_grad;
  if (!args.grads)
    no_grad.emplace();
  auto out = loaded.model->forward(in, {});
  if (args.grads)
    out.loss.backward();

  std::vector<std::pair<std::string, at::Tensor>> tensors = {
      {"logits", out.logits.detach().to(at::kFloat)},
      {"image_features", out.image_features.detach().to(at::kFloat)},
      {"vision_selected_features", out.vision_features.detach().to(at::kFloat)},
  };
  if (out.loss.defined())
    tensors.emplace_back("loss", out.loss.detach().to(at::kFloat));
  for (const auto& [name, param] : trainable) {
    MOTIF_CHECK(param.grad().defined(), "no gradient reached {}", name);
    tensors.emplace_back("grad." + name, param.grad().to(at::kFloat));
  }
  std::map<std::string, std::string> metadata = {{"producer", "motif forward"}};
  if (adapter)
    metadata["adapter"] = args.adapter;
  weights::write_safetensors(args.out, tensors, metadata);
  log_info("wrote {} (logits {}{}{})",
           args.out,
           shape_str(out.logits.sizes()),
           out.loss.defined() ? fmt::format(", loss {:.6f}", out.loss.item<double>()) : "",
           args.grads ? fmt::format(", {} gradients", trainable.size()) : "");
}

}  // namespace motif::cli
