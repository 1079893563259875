#include "weights/weight_names.h"

#include <utility>

#include "common/strings.h"

namespace motif::weights {
namespace {

// (checkpoint prefix, canonical prefix), longest first where prefixes nest.
const std::vector<std::pair<std::string, std::string>>& prefix_rules() {
  static const std::vector<std::pair<std::string, std::string>> rules = {
      // llava-hf, on disk (canonical): identity.
      {"vision_tower.vision_model.", "vision_tower.vision_model."},
      {"multi_modal_projector.", "multi_modal_projector."},
      {"language_model.model.", "language_model.model."},
      {"language_model.lm_head.", "language_model.lm_head."},
      // llava-hf, transformers >= 4.52 in-memory names.
      {"model.language_model.", "language_model.model."},
      {"model.vision_tower.vision_model.", "vision_tower.vision_model."},
      {"model.multi_modal_projector.", "multi_modal_projector."},
      // original LLaVA (LlavaLlamaForCausalLM).
      {"model.vision_tower.vision_tower.vision_model.", "vision_tower.vision_model."},
      {"model.mm_projector.0.", "multi_modal_projector.linear_1."},
      {"model.mm_projector.2.", "multi_modal_projector.linear_2."},
      {"model.", "language_model.model."},
      {"lm_head.", "language_model.lm_head."},
      // a CLIPModel / CLIPVisionModel checkpoint (openai/clip-vit-large-patch14-336).
      {"vision_model.", "vision_tower.vision_model."},
  };
  return rules;
}

}  // namespace

std::string layout_name(Layout layout) {
  switch (layout) {
    case Layout::kLlavaHf: return "llava-hf (language_model.model.*, multi_modal_projector.*)";
    case Layout::kLlavaHfNew: return "llava-hf transformers>=4.52 (model.language_model.*)";
    case Layout::kOriginalLlava: return "original LLaVA (model.layers.*, model.mm_projector.*)";
    case Layout::kClipOnly: return "CLIP vision checkpoint (vision_model.*)";
    case Layout::kUnknown: return "unknown";
  }
  return "unknown";
}

Layout detect_layout(const std::vector<std::string>& names) {
  bool hf = false, hf_new = false, original = false, clip = false;
  for (const auto& n : names) {
    hf |= starts_with(n, "language_model.model.");
    hf_new |= starts_with(n, "model.language_model.");
    original |= starts_with(n, "model.layers.") || starts_with(n, "model.mm_projector.");
    clip |= starts_with(n, "vision_model.");
  }
  if (hf) return Layout::kLlavaHf;
  if (hf_new) return Layout::kLlavaHfNew;
  if (original) return Layout::kOriginalLlava;
  if (clip) return Layout::kClipOnly;
  return Layout::kUnknown;
}

std::optional<std::string> canonical_name(const std::string& name) {
  for (const auto& [from, to] : prefix_rules()) {
    if (starts_with(name, from)) return to + name.substr(from.size());
  }
  // CLIP text tower and heads, when a full CLIPModel file is given as the vision source.
  if (starts_with(name, "text_model.") || name == "logit_scale" ||
      starts_with(name, "visual_projection.") || starts_with(name, "text_projection.")) {
    return "clip_unused." + name;
  }
  return std::nullopt;
}

bool is_known_unused(const std::string& canonical) {
  return ends_with(canonical, ".inv_freq") || ends_with(canonical, ".position_ids") ||
         starts_with(canonical, "vision_tower.vision_model.post_layernorm.") ||
         starts_with(canonical, "clip_unused.");
}

std::string original_llava_name(const std::string& canonical) {
  const std::vector<std::pair<std::string, std::string>> rules = {
      {"vision_tower.vision_model.", "model.vision_tower.vision_tower.vision_model."},
      {"multi_modal_projector.linear_1.", "model.mm_projector.0."},
      {"multi_modal_projector.linear_2.", "model.mm_projector.2."},
      {"language_model.model.", "model."},
      {"language_model.lm_head.", "lm_head."},
  };
  for (const auto& [from, to] : rules) {
    if (starts_with(canonical, from)) return to + canonical.substr(from.size());
  }
  return canonical;
}

}  // namespace motif::weights
