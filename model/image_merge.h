// Splicing projected image features into the token sequence (spec §4; transformers 4.40
// `_merge_input_ids_with_image_features`, original LLaVA `prepare_inputs_labels_for_multimodal`).
// Two conventions, decided per sample from the number of image tokens it holds:
//   one placeholder per image (original LLaVA -200, HF ≤4.44): the token becomes P positions;
//   P placeholders per image (newer llava-hf processors): features replace them in place.
// Images are consumed in order across the batch. Output is right-padded; pad-token embeddings are
// zero (HF 4.40), image positions have mask 1 and label ignore_index, and
// position_ids = cumsum(mask) - 1 with masked positions set to 1 (HF 4.40).
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>

namespace motif::model {

struct MergeOptions {
  int64_t image_token_index = 32000;  // also accepted: -200 (original LLaVA's IMAGE_TOKEN_INDEX)
  int64_t pad_token_id = -1;          // -1: none
  int64_t ignore_index = -100;
};

struct MergedInputs {
  at::Tensor inputs_embeds;   // [B, T, D]
  at::Tensor attention_mask;  // [B, T] int64
  at::Tensor position_ids;    // [B, T] int64
  at::Tensor labels;          // [B, T] int64, undefined when no labels were given
};

using EmbedFn = std::function<at::Tensor(const at::Tensor& ids)>;  // [B, L] -> [B, L, D]

// input_ids/attention_mask/labels [B, L]; image_features [N, P, D] (N = total image count).
MergedInputs merge_image_features(const at::Tensor& input_ids, const at::Tensor& attention_mask,
                                  const at::Tensor& labels, const at::Tensor& image_features,
                                  const EmbedFn& embed, const MergeOptions& options);

// HF 4.40 position ids for a merged mask: cumsum(mask) - 1, masked positions set to 1.
at::Tensor position_ids_from_mask(const at::Tensor& attention_mask);

}  // namespace motif::model
