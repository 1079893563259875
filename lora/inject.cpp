#include "lora/inject.h"

#include <torch/torch.h>

#include "common/error.h"
#include "common/log.h"

namespace motif::lora {
namespace {
const char* const kProjectorNames[] = {"multi_modal_projector.linear_1.weight",
                                       "multi_modal_projector.linear_1.bias",
                                       "multi_modal_projector.linear_2.weight",
                                       "multi_modal_projector.linear_2.bias"};
}  // namespace

Adapter inject_lora(model::Llava& model, const LoraConfig& config, uint64_t seed) {
  config.validate("LoRA config");
  std::vector<LoraLayer> layers;
  uint64_t index = 0;
  // named_modules() is depth-first in registration order, so seeds are stable per module.
  for (const auto& item : model->named_modules(/*name_prefix=*/"", /*include_self=*/false)) {
    auto linear = std::dynamic_pointer_cast<model::LinearImpl>(item.value());
    if (!linear || !config.matches(item.key()))
      continue;
    if (linear->delta() || linear->named_children().find("lora_A") != nullptr) {
      throw ConfigError(
          fmt::format("{}: already has LoRA (inject_lora called twice?)", item.key()));
    }
    auto delta = std::make_shared<LoraDelta>(
        *linear, config.r, config.scaling(), config.lora_dropout, seed + index++);
    linear->set_delta(delta);
    layers.push_back({item.key(), model::Linear(linear), delta});
  }
  if (layers.empty()) {
    throw ConfigError(
        fmt::format("LoRA target_modules {} matched no Linear of the model (names "
                    "look like language_model.model.layers.0.self_attn.q_proj)",
                    config.targets_description()));
  }
  log_info("LoRA: r={} alpha={} scaling={} on {} modules ({})",
           config.r,
           config.lora_alpha,
           config.scaling(),
           layers.size(),
           config.targets_description());
  return Adapter(config, std::move(layers));
}

std::vector<std::pair<std::string, at::Tensor>> named_trainable_parameters(model::Llava& model,
                                                                           const Adapter& adapter) {
  for (auto& p : model->parameters(/*recurse=*/true)) p.requires_grad_(false);
  auto out = adapter.named_parameters();
  auto params = model->named_parameters(/*recurse=*/true);
  for (const char* name : kProjectorNames) {
    auto* p = params.find(name);
    MOTIF_CHECK(p != nullptr, "model has no parameter {}", name);
    out.emplace_back(name, *p);
  }
  for (auto& item : out) item.second.requires_grad_(true);
  return out;
}

std::vector<at::Tensor> trainable_parameters(model::Llava& model, const Adapter& adapter) {
  std::vector<at::Tensor> out;
  for (auto& item : named_trainable_parameters(model, adapter)) out.push_back(item.second);
  return out;
}

}  // namespace motif::lora
