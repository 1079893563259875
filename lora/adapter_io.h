// PEFT adapter folders (spec §7.3), as `PeftModel.save_pretrained` writes them, plus LLaVA's
// separately saved projector:
//   adapter_config.json              peft_type LORA, r, lora_alpha, target_modules, ... (minimal)
//   adapter_model.safetensors        base_model.model.<module>.lora_{A,B}.weight, F32,
//                                    __metadata__ {"format": "pt"}
//   non_lora_trainables.safetensors
//   base_model.model.multi_modal_projector.linear_{1,2}.{weight,bias}
//                                    (F32; the trained projector, like LLaVA's
//                                    non_lora_trainables.bin)
// Reading also accepts adapter_model.bin (torch.save) and non_lora_trainables.bin, and any key
// layout weight_names.h knows (original LLaVA `base_model.model.model.layers...`, llava-hf ≥ 4.52).
#pragma once

#include <string>

#include "lora/adapter.h"
#include "model/llava.h"

namespace motif::lora {

inline constexpr const char* kAdapterConfigFile = "adapter_config.json";
inline constexpr const char* kAdapterWeightsFile = "adapter_model.safetensors";
inline constexpr const char* kProjectorFile = "non_lora_trainables.safetensors";

// Writes the three files into `dir` atomically (temp folder, then rename over `dir`).
// Deterministic: save → load → save gives identical bytes.
void save_adapter(const std::string& dir, const Adapter& adapter, model::Llava& model);

// Reads `dir`'s config, injects LoRA into `model` with it, loads A/B strictly (every key used,
// every target filled, shapes checked) and the projector when present. Errors are WeightError /
// ConfigError naming the file and key (all problems in one message); on error the LoRA modules
// are removed again (the projector may already have been overwritten).
Adapter load_adapter(const std::string& dir, model::Llava& model);

}  // namespace motif::lora
