#include "model/config.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/install_paths.h"
#include "common/yaml_reader.h"

namespace motif::model {
namespace fs = std::filesystem;

int64_t LlavaConfig::image_tokens() const {
  const int64_t patches = vision.num_patches();
  return vision_feature_select_strategy == "full" ? patches + 1 : patches;
}

int64_t LlavaConfig::vision_layers_used() const {
  // hidden_states has num_hidden_layers + 1 entries; index k is the output of layer k.
  const int64_t n = vision.num_hidden_layers;
  return vision_feature_layer < 0 ? n + 1 + vision_feature_layer : vision_feature_layer;
}

void LlavaConfig::validate() const {
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw ConfigError(fmt::format("model config \"{}\": {}", name, what));
  };
  need(vision.hidden_size > 0 && vision.num_attention_heads > 0 &&
           vision.hidden_size % vision.num_attention_heads == 0,
       fmt::format("vision.hidden_size {} must be a positive multiple of vision.num_attention_heads {}",
                   vision.hidden_size, vision.num_attention_heads));
  need(vision.patch_size > 0 && vision.image_size % vision.patch_size == 0,
       fmt::format("vision.image_size {} must be a multiple of vision.patch_size {}",
                   vision.image_size, vision.patch_size));
  need(vision.hidden_act == "quick_gelu" || vision.hidden_act == "gelu",
       fmt::format("vision.hidden_act \"{}\" (supported: quick_gelu, gelu)", vision.hidden_act));
  need(text.hidden_size > 0 && text.num_attention_heads > 0 &&
           text.hidden_size % text.num_attention_heads == 0,
       fmt::format("text.hidden_size {} must be a positive multiple of text.num_attention_heads {}",
                   text.hidden_size, text.num_attention_heads));
  need(text.head_dim() % 2 == 0, fmt::format("text head_dim {} must be even for RoPE", text.head_dim()));
  need(text.num_key_value_heads > 0 && text.num_attention_heads % text.num_key_value_heads == 0,
       fmt::format("text.num_attention_heads {} must be a multiple of text.num_key_value_heads {}",
                   text.num_attention_heads, text.num_key_value_heads));
  need(text.hidden_act == "silu", fmt::format("text.hidden_act \"{}\" (supported: silu)", text.hidden_act));
  need(text.vocab_size > 0, "text.vocab_size must be positive");
  const int64_t used = vision_layers_used();
  need(used >= 0 && used <= vision.num_hidden_layers,
       fmt::format("vision_feature_layer {} out of range for {} vision layers", vision_feature_layer,
                   vision.num_hidden_layers));
  need(vision_feature_select_strategy == "default" || vision_feature_select_strategy == "patch" ||
           vision_feature_select_strategy == "full",
       fmt::format("vision_feature_select_strategy \"{}\" (supported: default, patch, full)",
                   vision_feature_select_strategy));
  need(projector_hidden_act == "gelu",
       fmt::format("projector_hidden_act \"{}\" (supported: gelu)", projector_hidden_act));
}

namespace {

template <typename T>
void take(const nlohmann::json& j, const char* key, T& out, const std::string& where) {
  if (!j.contains(key) || j.at(key).is_null()) return;
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: key \"{}\": {}", where, key, e.what()));
  }
}

}  // namespace

LlavaConfig load_hf_config(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  LlavaConfig c;
  c.name = fs::path(path).parent_path().filename().string();
  if (j.contains("mm_vision_tower") && !j.contains("vision_config")) {
    throw ConfigError(fmt::format("{}: an original LLaVA config.json (mm_vision_tower \"{}\") does not "
                                  "describe the vision tower; pass --config (a preset such as "
                                  "llava-1.5-7b, or a YAML file)",
                                  path, j.at("mm_vision_tower").is_string() ? j.at("mm_vision_tower").get<std::string>() : "?"));
  }
  if (!j.contains("text_config") || !j.contains("vision_config")) {
    throw ConfigError(fmt::format("{}: expected an HF LlavaConfig with \"text_config\" and "
                                  "\"vision_config\"",
                                  path));
  }
  const auto& v = j.at("vision_config");
  const auto vw = path + ": vision_config";
  take(v, "hidden_size", c.vision.hidden_size, vw);
  take(v, "num_hidden_layers", c.vision.num_hidden_layers, vw);
  take(v, "num_attention_heads", c.vision.num_attention_heads, vw);
  take(v, "intermediate_size", c.vision.intermediate_size, vw);
  take(v, "image_size", c.vision.image_size, vw);
  take(v, "patch_size", c.vision.patch_size, vw);
  take(v, "num_channels", c.vision.num_channels, vw);
  take(v, "layer_norm_eps", c.vision.layer_norm_eps, vw);
  take(v, "hidden_act", c.vision.hidden_act, vw);
  const auto& t = j.at("text_config");
  const auto tw = path + ": text_config";
  // LlamaConfig defaults (transformers) where llava-hf files are silent.
  c.text.hidden_size = 4096;
  c.text.rms_norm_eps = 1e-6;
  take(t, "hidden_size", c.text.hidden_size, tw);
  take(t, "num_hidden_layers", c.text.num_hidden_layers, tw);
  take(t, "num_attention_heads", c.text.num_attention_heads, tw);
  c.text.num_key_value_heads = c.text.num_attention_heads;
  take(t, "num_key_value_heads", c.text.num_key_value_heads, tw);
  take(t, "intermediate_size", c.text.intermediate_size, tw);
  take(t, "vocab_size", c.text.vocab_size, tw);
  take(t, "max_position_embeddings", c.text.max_position_embeddings, tw);
  take(t, "rms_norm_eps", c.text.rms_norm_eps, tw);
  take(t, "rope_theta", c.text.rope_theta, tw);
  take(t, "hidden_act", c.text.hidden_act, tw);
  if (t.contains("rope_scaling") && !t.at("rope_scaling").is_null()) {
    throw ConfigError(fmt::format("{}: rope_scaling is not supported", tw));
  }
  take(j, "image_token_index", c.image_token_index, path);
  c.pad_token_id = -1;
  take(j, "pad_token_id", c.pad_token_id, path);
  take(j, "ignore_index", c.ignore_index, path);
  take(j, "vision_feature_layer", c.vision_feature_layer, path);
  take(j, "vision_feature_select_strategy", c.vision_feature_select_strategy, path);
  take(j, "projector_hidden_act", c.projector_hidden_act, path);
  c.validate();
  return c;
}

LlavaConfig llava_config_from_yaml(const YAML::Node& node, const std::string& where) {
  LlavaConfig c;
  YamlReader top(node, where, "model.");
  top.get("name", c.name);
  top.get("image_token_index", c.image_token_index);
  top.get("pad_token_id", c.pad_token_id);
  top.get("ignore_index", c.ignore_index);
  top.get("vision_feature_layer", c.vision_feature_layer);
  top.get("vision_feature_select_strategy", c.vision_feature_select_strategy);
  top.get("projector_hidden_act", c.projector_hidden_act);
  if (auto v = top.child("vision")) {
    YamlReader r(v, where, "model.vision.");
    r.get("hidden_size", c.vision.hidden_size);
    r.get("num_hidden_layers", c.vision.num_hidden_layers);
    r.get("num_attention_heads", c.vision.num_attention_heads);
    r.get("intermediate_size", c.vision.intermediate_size);
    r.get("image_size", c.vision.image_size);
    r.get("patch_size", c.vision.patch_size);
    r.get("num_channels", c.vision.num_channels);
    r.get("layer_norm_eps", c.vision.layer_norm_eps);
    r.get("hidden_act", c.vision.hidden_act);
    r.reject_unknown();
  }
  if (auto t = top.child("text")) {
    YamlReader r(t, where, "model.text.");
    r.get("hidden_size", c.text.hidden_size);
    r.get("num_hidden_layers", c.text.num_hidden_layers);
    r.get("num_attention_heads", c.text.num_attention_heads);
    c.text.num_key_value_heads = c.text.num_attention_heads;
    r.get("num_key_value_heads", c.text.num_key_value_heads);
    r.get("intermediate_size", c.text.intermediate_size);
    r.get("vocab_size", c.text.vocab_size);
    r.get("max_position_embeddings", c.text.max_position_embeddings);
    r.get("rms_norm_eps", c.text.rms_norm_eps);
    r.get("rope_theta", c.text.rope_theta);
    r.get("hidden_act", c.text.hidden_act);
    r.reject_unknown();
  }
  top.reject_unknown();
  c.validate();
  return c;
}

LlavaConfig load_yaml_config(const std::string& path) {
  YAML::Node root = load_yaml_file(path, "model config");
  // A run config (configs/tiny.yaml) names its model under `model:` by preset or config file;
  // a preset file (configs/models/tiny.yaml) is the architecture itself.
  if (root.IsMap() && root["model"] && root["model"].IsMap()) {
    const YAML::Node m = root["model"];
    if (m["config"] && !m["config"].as<std::string>().empty()) return load_config(m["config"].as<std::string>());
    if (m["preset"] && !m["preset"].as<std::string>().empty()) return load_config(m["preset"].as<std::string>());
    return llava_config_from_yaml(m, path);
  }
  return llava_config_from_yaml(root, path);
}

LlavaConfig load_config(const std::string& given) {
  const std::string path_or_preset = resolve_shipped(given);
  const fs::path p(path_or_preset);
  const auto ext = p.extension().string();
  if (ext == ".json") return load_hf_config(path_or_preset);
  if (ext == ".yaml" || ext == ".yml") return load_yaml_config(path_or_preset);
  if (fs::is_directory(p) && fs::exists(p / "config.json")) return load_hf_config((p / "config.json").string());
  // Presets: configs/models/<name>.yaml, then configs/<name>.yaml (llava-1.5-7b lives there).
  for (const auto& base : {shipped_root() / "configs", fs::path("configs")}) {
    for (const auto& candidate : {base / "models" / (path_or_preset + ".yaml"), base / (path_or_preset + ".yaml")}) {
      if (fs::exists(candidate)) return load_yaml_config(candidate.string());
    }
  }
  throw ConfigError(fmt::format("\"{}\": not a config.json, a YAML file or a preset in configs/ "
                                "(tiny, small, llava-1.5-7b)",
                                path_or_preset));
}

std::string to_hf_config_json(const LlavaConfig& c) {
  nlohmann::ordered_json j;
  j["architectures"] = {"LlavaForConditionalGeneration"};
  j["model_type"] = "llava";
  j["ignore_index"] = c.ignore_index;
  j["image_token_index"] = c.image_token_index;
  if (c.pad_token_id >= 0) j["pad_token_id"] = c.pad_token_id;
  j["projector_hidden_act"] = c.projector_hidden_act;
  j["vision_feature_layer"] = c.vision_feature_layer;
  j["vision_feature_select_strategy"] = c.vision_feature_select_strategy;
  j["text_config"] = {{"model_type", "llama"},
                      {"hidden_size", c.text.hidden_size},
                      {"intermediate_size", c.text.intermediate_size},
                      {"num_hidden_layers", c.text.num_hidden_layers},
                      {"num_attention_heads", c.text.num_attention_heads},
                      {"num_key_value_heads", c.text.num_key_value_heads},
                      {"vocab_size", c.text.vocab_size},
                      {"max_position_embeddings", c.text.max_position_embeddings},
                      {"rms_norm_eps", c.text.rms_norm_eps},
                      {"rope_theta", c.text.rope_theta},
                      {"hidden_act", c.text.hidden_act}};
  j["vision_config"] = {{"model_type", "clip_vision_model"},
                        {"hidden_size", c.vision.hidden_size},
                        {"intermediate_size", c.vision.intermediate_size},
                        {"num_hidden_layers", c.vision.num_hidden_layers},
                        {"num_attention_heads", c.vision.num_attention_heads},
                        {"image_size", c.vision.image_size},
                        {"patch_size", c.vision.patch_size},
                        {"num_channels", c.vision.num_channels},
                        {"layer_norm_eps", c.vision.layer_norm_eps},
                        {"hidden_act", c.vision.hidden_act}};
  return j.dump(2) + "\n";
}

}  // namespace motif::model
