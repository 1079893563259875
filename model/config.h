// Model configuration: CLIP vision tower, projector, LLaMA decoder, LLaVA glue.
// Sources: an HF LlavaConfig `config.json` (vision_config / text_config) or a YAML preset in
// configs/ (tiny, small, llava-1.5-7b). Defaults follow transformers' CLIPVisionConfig and
// LlamaConfig where the file is silent; validate() checks cross-field rules.
#pragma once

#include <cstdint>
#include <string>

namespace YAML {
class Node;
}

namespace motif::model {

struct ClipVisionConfig {
  int64_t hidden_size = 1024;
  int64_t num_hidden_layers = 24;
  int64_t num_attention_heads = 16;
  int64_t intermediate_size = 4096;
  int64_t image_size = 336;
  int64_t patch_size = 14;
  int64_t num_channels = 3;
  double layer_norm_eps = 1e-5;
  std::string hidden_act = "quick_gelu";

  int64_t num_patches() const { return (image_size / patch_size) * (image_size / patch_size); }
  int64_t head_dim() const { return hidden_size / num_attention_heads; }
};

struct LlamaConfig {
  int64_t hidden_size = 4096;
  int64_t num_hidden_layers = 32;
  int64_t num_attention_heads = 32;
  int64_t num_key_value_heads = 32;
  int64_t intermediate_size = 11008;
  int64_t vocab_size = 32000;
  int64_t max_position_embeddings = 4096;
  double rms_norm_eps = 1e-5;
  double rope_theta = 10000.0;
  std::string hidden_act = "silu";

  int64_t head_dim() const { return hidden_size / num_attention_heads; }
};

struct LlavaConfig {
  ClipVisionConfig vision;
  LlamaConfig text;
  int64_t image_token_index = 32000;  // llava-hf; original LLaVA uses -200 in input ids
  int64_t pad_token_id = 32001;       // -1: none
  int64_t ignore_index = -100;
  int64_t vision_feature_layer = -2;  // index into hidden_states (0 = embeddings)
  std::string vision_feature_select_strategy = "default";  // "default"/"patch": drop CLS; "full"
  std::string projector_hidden_act = "gelu";
  std::string name = "custom";

  // Image tokens per image after feature selection.
  int64_t image_tokens() const;
  // Encoder layers that must run to produce the selected hidden state.
  int64_t vision_layers_used() const;

  void validate() const;  // throws ConfigError naming the field
};

// From an HF config.json file (LlavaConfig with vision_config / text_config).
LlavaConfig load_hf_config(const std::string& path);
// From a YAML file (our preset format; see configs/models/tiny.yaml). `where` prefixes errors.
LlavaConfig load_yaml_config(const std::string& path);
LlavaConfig llava_config_from_yaml(const YAML::Node& node, const std::string& where);
// Dispatches on extension: .json → HF, .yaml/.yml → YAML; a bare preset name resolves to
// configs/<name>.yaml next to the source tree or the binary.
LlavaConfig load_config(const std::string& path_or_preset);
// Serialises as an HF-style config.json (what `motif convert` writes).
std::string to_hf_config_json(const LlavaConfig& config);

}  // namespace motif::model
