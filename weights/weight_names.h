// The one name table. Canonical names are the llava-hf on-disk names (transformers < 4.52):
//   vision_tower.vision_model.*  multi_modal_projector.linear_{1,2}.*
//   language_model.model.*       language_model.lm_head.weight
// Every supported layout maps onto them name by name (spec §1.4, §2, §3.4):
//   original LLaVA   model.layers.* model.embed_tokens.* model.norm.* lm_head.weight
//                    model.mm_projector.{0,2}.* model.vision_tower.vision_tower.vision_model.*
//   separate CLIP    vision_model.*  (text_model.*, *_projection, logit_scale: unused)
//   llava-hf ≥4.52   model.language_model.* model.vision_tower.* model.multi_modal_projector.*
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace motif::weights {

enum class Layout { kLlavaHf, kLlavaHfNew, kOriginalLlava, kClipOnly, kUnknown };

std::string layout_name(Layout layout);

// Decides from the names present (a combined LLaVA + CLIP source reports the LLaVA layout).
Layout detect_layout(const std::vector<std::string>& names);

// Canonical name for a checkpoint name; nullopt when the name belongs to no known layout.
std::optional<std::string> canonical_name(const std::string& name);

// Names that checkpoints carry but LLaVA never uses: *.inv_freq, *.position_ids, CLIP's
// post_layernorm, text tower and projections. (Vision layers past the selected one are decided by
// the loader, which knows the config.)
bool is_known_unused(const std::string& canonical);

// Reverse map for writing original-LLaVA names (used by tests and `motif convert --layout`).
std::string original_llava_name(const std::string& canonical);

}  // namespace motif::weights
