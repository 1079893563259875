// The identity of a frozen vision tower, for the feature cache (`motif cache-features`): a 64-bit
// hash of everything that determines LlavaImpl::vision_features(pixel_values) — the name, shape,
// dtype and bytes of every tensor below vision_tower.vision_model (parameters and buffers, in name
// order), the selected layer and strategy, and the tower's image size, patch size, activation and
// layer-norm epsilon. Two sessions with equal hashes produce bit-identical features; a different
// init seed, checkpoint, dtype (e.g. train.bf16) or select layer gives another hash.
//
// Usage:
//   const std::string h = vision_hash_hex(vision_weights_hash(*model));  // "3f0c…" (16 hex digits)
#pragma once

#include <cstdint>
#include <string>

namespace motif::model {
class LlavaImpl;
}  // namespace motif::model

namespace motif::weights {

uint64_t vision_weights_hash(model::LlavaImpl& model);

// 16 lowercase hex digits (how shards store it: /features/vision_features attr vision_hash).
std::string vision_hash_hex(uint64_t hash);

}  // namespace motif::weights
