# PEFT-exact LoRA: config, the LoRA branch, injection, merge/unmerge, adapter folders.
motif_library(motif_lora
  SRCS lora_config.cpp lora_linear.cpp adapter.cpp inject.cpp adapter_io.cpp
  DEPS motif_weights motif_model nlohmann_json::nlohmann_json fmt::fmt)
