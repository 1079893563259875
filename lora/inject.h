// Attaching LoRA to a Llava model (PEFT `inject_adapter` for LoraModel) and choosing what trains.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Tensor.h>

#include "lora/adapter.h"
#include "lora/lora_config.h"
#include "model/llava.h"

namespace motif::lora {

// Every model::LinearImpl whose canonical module name matches `config` gets a LoraDelta
// (A ~ PEFT's kaiming init from `seed`, B = 0, so the model output is unchanged). Throws
// ConfigError naming the pattern when nothing matches, or when a target already has LoRA.
Adapter inject_lora(model::Llava& model, const LoraConfig& config, uint64_t seed);

// The MotIF recipe (spec §7.1): LoRA A/B + the 4 projector tensors require grad; the vision
// tower and the base LLM do not. Returns the trainable tensors (LoRA first, then projector).
std::vector<at::Tensor> trainable_parameters(model::Llava& model, const Adapter& adapter);

// Same tensors (also sets requires_grad) named as golden_lora.safetensors names them: adapter keys
// for LoRA, HF names (multi_modal_projector.linear_1.weight) for the projector.
std::vector<std::pair<std::string, at::Tensor>> named_trainable_parameters(model::Llava& model,
                                                                           const Adapter& adapter);

}  // namespace motif::lora
