#include "lora/adapter.h"

#include <torch/torch.h>

#include "common/error.h"

namespace motif::lora {

std::string adapter_key(const std::string& module, char which) {
  return "base_model.model." + module + ".lora_" + std::string(1, which) + ".weight";
}

Adapter::Adapter(LoraConfig config, std::vector<LoraLayer> layers)
    : config_(std::move(config)), layers_(std::move(layers)) {}

std::vector<std::pair<std::string, at::Tensor>> Adapter::named_parameters() const {
  std::vector<std::pair<std::string, at::Tensor>> out;
  out.reserve(2 * layers_.size());
  for (const auto& l : layers_) {
    out.emplace_back(adapter_key(l.module, 'A'), l.delta->lora_A());
    out.emplace_back(adapter_key(l.module, 'B'), l.delta->lora_B());
  }
  return out;
}

std::vector<at::Tensor> Adapter::parameters() const {
  std::vector<at::Tensor> out;
  for (auto& item : named_parameters()) out.push_back(item.second);
  return out;
}

void Adapter::set_training(bool on) {
  for (auto& l : layers_) l.delta->set_training(on);
}

void Adapter::round_factors_to_bf16() {
  for (auto& l : layers_) l.delta->round_factors_to_bf16();
}

void Adapter::set_bf16_products(bool on) {
  for (auto& l : layers_) l.delta->set_bf16_products(on);
}

// A layer is merged exactly when its Linear no longer runs the delta.
bool Adapter::merged() const {
  return !layers_.empty() && !layers_.front().base->delta();
}

void Adapter::merge() {
  at::NoGradGuard no_grad;
  for (auto& l : layers_) {
    if (!l.base->delta())
      continue;
    auto& w = l.base->weight;
    w.copy_((w.to(at::kFloat) + l.delta->delta_weight()).to(w.scalar_type()));
    l.base->set_delta(nullptr);
  }
}

void Adapter::unmerge() {
  at::NoGradGuard no_grad;
  for (auto& l : layers_) {
    if (l.base->delta())
      continue;
    auto& w = l.base->weight;
    w.copy_((w.to(at::kFloat) - l.delta->delta_weight()).to(w.scalar_type()));
    l.base->set_delta(l.delta);
  }
}

void Adapter::merge_and_unload() {
  merge();
  unload();
}

void Adapter::unload() {
  for (auto& l : layers_) {
    l.base->set_delta(nullptr);
    l.base->unregister_module("lora_A");
    l.base->unregister_module("lora_B");
  }
  layers_.clear();
}

}  // namespace motif::lora
