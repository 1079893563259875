// A LoRA adapter attached to a Llava model: the config plus one LoraDelta per target Linear.
// Parameter keys are PEFT's adapter keys (spec §7.3, transformers < 4.52 layout):
//   base_model.model.<canonical module>.lora_{A,B}.weight
//   e.g. base_model.model.language_model.model.layers.0.self_attn.q_proj.lora_A.weight
//
// Usage:
//   auto adapter = lora::inject_lora(*model, config, /*seed=*/0);   // inject.h
//   auto params = lora::trainable_parameters(*model, adapter);      // LoRA + projector
//   adapter.set_training(true);
//   ...train...; lora::save_adapter(dir, adapter, *model);          // adapter_io.h
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Tensor.h>

#include "lora/lora_config.h"
#include "lora/lora_linear.h"
#include "model/linear.h"

namespace motif::lora {

struct LoraLayer {
  std::string module;  // canonical module name, e.g. language_model.model.layers.0.mlp.up_proj
  model::Linear base{nullptr};
  std::shared_ptr<LoraDelta> delta;
};

// "base_model.model.<module>.lora_A.weight" (which = 'A' or 'B').
std::string adapter_key(const std::string& module, char which);

class Adapter {
 public:
  Adapter(LoraConfig config, std::vector<LoraLayer> layers);

  const LoraConfig& config() const { return config_; }

  const std::vector<LoraLayer>& layers() const { return layers_; }

  // (adapter key, tensor) for every lora_A / lora_B, in module order (A before B).
  std::vector<std::pair<std::string, at::Tensor>> named_parameters() const;
  std::vector<at::Tensor> parameters() const;
  // Dropout on/off for every LoRA branch (model->train()/eval() also reach them).
  void set_training(bool on);
  // Every branch's A and B rounded to bf16 (LoraDelta::round_factors_to_bf16): scoring only.
  void round_factors_to_bf16();
  // Every branch's products on the bf16 GEMM in training (LoraDelta::set_bf16_products; train.bf16_lora).
  void set_bf16_products(bool on);

  // W ← W + scaling·B·A (fp32, cast to W's dtype); merged layers skip the delta. Idempotent.
  void merge();
  // W ← W − scaling·B·A and the delta is used again.
  void unmerge();
  bool merged() const;
  // Merges, then removes lora_A / lora_B from the model (for `motif merge`); the adapter is empty.
  void merge_and_unload();
  // Removes the LoRA modules from the model without merging (undoes inject_lora).
  void unload();

 private:
  LoraConfig config_;
  std::vector<LoraLayer> layers_;  // copies of an Adapter share these layers
};

}  // namespace motif::lora
