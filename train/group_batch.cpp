#include "train/group_batch.h"

#include <torch/torch.h>

#include <algorithm>

#include "common/error.h"

namespace motif::train {
namespace {

at::Tensor padded_rows(const std::vector<std::vector<int64_t>>& seqs, int64_t pad, at::Tensor* mask) {
  size_t len = 0;
  for (const auto& s : seqs) len = std::max(len, s.size());
  const auto rows = static_cast<int64_t>(seqs.size());
  auto ids = at::full({rows, static_cast<int64_t>(len)}, pad, at::kLong);
  *mask = at::zeros({rows, static_cast<int64_t>(len)}, at::kLong);
  auto* id = ids.data_ptr<int64_t>();
  auto* m = mask->data_ptr<int64_t>();
  for (size_t r = 0; r < seqs.size(); ++r) {
    std::copy(seqs[r].begin(), seqs[r].end(), id + r * len);
    std::fill(m + r * len, m + r * len + seqs[r].size(), 1);
  }
  return ids;
}


// A group's prompts split at their longest common prefix (through the image, before the first
// description's "▁"): the prefix's ids, and each prompt's continuation up to its answer position.
struct GroupSplit {
  std::vector<int64_t> prefix;
  std::vector<std::vector<int64_t>> continuations;  // one per member, through the "▁" before the digit
  std::vector<int64_t> positions;                   // each continuation's answer index
};

GroupSplit split_group(const BatchBuilder& builder, const std::vector<Example>& members, size_t g) {
  if (members.empty()) throw DataError(fmt::format("group {} of the batch has no prompts", g));
  std::vector<processor::PromptIds> prompts;
  size_t common = SIZE_MAX;
  for (const auto& ex : members) {
    if (ex.task != members.front().task || ex.demo_id != members.front().demo_id) {
      throw DataError(fmt::format("a shared-prefix group needs one demo (image) and one task, got demo {} "
                                  "\"{}\" beside demo {} \"{}\"", ex.demo_id, ex.task,
                                  members.front().demo_id, members.front().task));
    }
    prompts.push_back(builder.prompt_ids(ex));
    const auto& ids = prompts.back().ids;
    const auto& first = prompts.front().ids;
    size_t n = 0;
    while (n < ids.size() && n < first.size() && ids[n] == first[n]) ++n;
    common = std::min({common, n, static_cast<size_t>(prompts.back().space_index)});
  }
  // The prefix must hold the image (its features are spliced into the prefix only).
  const auto& first = prompts.front().ids;
  const auto image_at = std::find(first.begin(), first.end(), builder.config().image_token_index) - first.begin();
  if (static_cast<size_t>(image_at) >= common) {
    throw DataError(fmt::format("demo {}: the group's prompts differ before the image (common prefix {} "
                                "tokens, image at {})", members.front().demo_id, common, image_at));
  }
  GroupSplit out;
  out.prefix.assign(first.begin(), first.begin() + static_cast<std::ptrdiff_t>(common));
  for (const auto& p : prompts) {
    const auto end = static_cast<size_t>(p.space_index) + 1;
    out.continuations.emplace_back(p.ids.begin() + static_cast<std::ptrdiff_t>(common),
                                   p.ids.begin() + static_cast<std::ptrdiff_t>(end));
    out.positions.push_back(p.space_index - static_cast<int64_t>(common));
  }
  return out;
}

}  // namespace

GroupShape group_shape(const BatchBuilder& builder, const std::vector<Example>& group) {
  const auto split = split_group(builder, group, 0);
  GroupShape shape{static_cast<int64_t>(split.prefix.size()), 0, static_cast<int64_t>(group.size())};
  for (const auto& c : split.continuations) shape.continuation_tokens = std::max(shape.continuation_tokens, static_cast<int64_t>(c.size()));
  return shape;
}

GroupBatch build_group_batch(const BatchBuilder& builder, const std::vector<std::vector<Example>>& groups) {
  MOTIF_CHECK(!groups.empty(), "empty group batch");
  const auto& config = builder.config();
  const int64_t pad = config.pad_token_id >= 0 ? config.pad_token_id : 0;
  std::vector<std::vector<int64_t>> prefixes, continuations;
  std::vector<int64_t> group_of_row, positions, labels;
  std::vector<at::Tensor> pixels;
  GroupBatch out;
  for (size_t g = 0; g < groups.size(); ++g) {
    const auto& members = groups[g];
    auto split = split_group(builder, members, g);
    out.prefix_tokens += static_cast<int64_t>(split.prefix.size()) - 1;
    prefixes.push_back(std::move(split.prefix));
    for (size_t k = 0; k < members.size(); ++k) {
      out.continuation_tokens += static_cast<int64_t>(split.continuations[k].size());
      continuations.push_back(std::move(split.continuations[k]));
      group_of_row.push_back(static_cast<int64_t>(g));
      positions.push_back(split.positions[k]);
      labels.push_back(members[k].label);
      out.examples.push_back(&members[k]);
    }
    const auto& cached = members.front().vision_features;  // [T, Dv] from the feature cache
    pixels.push_back(cached.defined() ? cached.to(at::kFloat) : builder.pixel_values(members.front()));
    if (g > 0 && cached.defined() != groups[0].front().vision_features.defined()) {
      throw DataError(fmt::format("demo {}: batch mixes groups with and without cached vision features",
                                  members.front().demo_id));
    }
  }
  auto& in = out.inputs;
  in.prefix_ids = padded_rows(prefixes, pad, &in.prefix_mask);
  in.continuation_ids = padded_rows(continuations, pad, &in.continuation_mask);
  in.group_of_row = at::tensor(group_of_row, at::kLong);
  in.logit_positions = at::tensor(positions, at::kLong);
  (groups.front().front().vision_features.defined() ? in.vision_features : in.pixel_values) = at::stack(pixels);
  out.answer_labels = at::tensor(labels, at::kLong);
  return out;
}

std::vector<std::vector<Example>> group_by_demo(std::vector<Example> examples) {
  std::vector<std::vector<Example>> out;
  for (auto& ex : examples) {
    if (out.empty() || out.back().front().demo_id != ex.demo_id) out.emplace_back();
    out.back().push_back(std::move(ex));
  }
  return out;
}

}  // namespace motif::train
