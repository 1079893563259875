#include "model/image_merge.h"

#include <torch/torch.h>

#include <vector>

#include "common/error.h"

namespace motif::model {

at::Tensor position_ids_from_mask(const at::Tensor& attention_mask) {
  return (attention_mask.cumsum(-1) - 1).masked_fill(attention_mask == 0, 1);
}

MergedInputs merge_image_features(const at::Tensor& input_ids, const at::Tensor& attention_mask,
                                  const at::Tensor& labels, const at::Tensor& image_features,
                                  const EmbedFn& embed, const MergeOptions& opt) {
  const int64_t batch = input_ids.size(0), len = input_ids.size(1);
  const bool has_labels = labels.defined();
  const int64_t n_images = image_features.defined() ? image_features.size(0) : 0;
  const int64_t per_image = image_features.defined() ? image_features.size(1) : 0;
  const auto ids_cpu = input_ids.to(at::kCPU).to(at::kLong).contiguous();
  const auto is_image = (ids_cpu == opt.image_token_index) | (ids_cpu == -200);
  // Embed the text ids (image ids replaced by 0; their rows are never used).
  auto text_embeds = embed(input_ids.masked_fill(is_image, 0));           // (B, L, D)
  // Frozen bf16 embeddings beside an fp32 (trainable) projector: splice in the features' dtype.
  if (image_features.defined()) text_embeds = text_embeds.to(image_features.scalar_type());
  if (opt.pad_token_id >= 0) {
    text_embeds = text_embeds.masked_fill((input_ids == opt.pad_token_id).unsqueeze(-1), 0.0);
  }
  const auto* img = is_image.data_ptr<bool>();
  std::vector<at::Tensor> seq_embeds, seq_masks, seq_labels;
  int64_t next_image = 0, max_len = 0;
  for (int64_t b = 0; b < batch; ++b) {
    // Expanded convention when every run of image tokens is a multiple of P long.
    bool expanded = per_image > 1;
    bool any_image = false;
    for (int64_t t = 0; t < len;) {
      if (!img[b * len + t]) {
        ++t;
        continue;
      }
      int64_t run = 0;
      while (t < len && img[b * len + t]) ++t, ++run;
      any_image = true;
      expanded = expanded && run % per_image == 0;
    }
    expanded = expanded && any_image;
    std::vector<at::Tensor> parts, masks, labs;
    int64_t t = 0;
    while (t < len) {
      int64_t end = t;
      while (end < len && !img[b * len + end]) ++end;
      if (end > t) {  // a text run [t, end)
        parts.push_back(text_embeds[b].slice(0, t, end));
        masks.push_back(attention_mask[b].slice(0, t, end).to(at::kLong));
        if (has_labels) labs.push_back(labels[b].slice(0, t, end).to(at::kLong));
        t = end;
        continue;
      }
      MOTIF_CHECK(next_image < n_images,
                  "sample {} has more image tokens than the {} images given", b, n_images);
      parts.push_back(image_features[next_image++]);
      masks.push_back(at::ones({per_image}, at::kLong));
      if (has_labels) labs.push_back(at::full({per_image}, opt.ignore_index, at::kLong));
      t += expanded ? per_image : 1;
    }
    seq_embeds.push_back(at::cat(parts, 0));
    seq_masks.push_back(at::cat(masks, 0));
    if (has_labels) seq_labels.push_back(at::cat(labs, 0));
    max_len = std::max(max_len, seq_embeds.back().size(0));
  }
  MOTIF_CHECK(next_image == n_images, "{} images given but the input ids hold {} image tokens",
              n_images, next_image);
  MergedInputs out;
  std::vector<at::Tensor> e, m, l;
  for (int64_t b = 0; b < batch; ++b) {
    const int64_t pad = max_len - seq_embeds[b].size(0);  // right padding
    e.push_back(at::constant_pad_nd(seq_embeds[b], {0, 0, 0, pad}, 0.0));
    m.push_back(at::constant_pad_nd(seq_masks[b], {0, pad}, 0));
    if (has_labels) l.push_back(at::constant_pad_nd(seq_labels[b], {0, pad}, opt.ignore_index));
  }
  out.inputs_embeds = at::stack(e);
  out.attention_mask = at::stack(m);
  out.position_ids = position_ids_from_mask(out.attention_mask);
  if (has_labels) out.labels = at::stack(l);
  return out;
}

}  // namespace motif::model
