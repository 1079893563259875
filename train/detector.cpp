#include "train/detector.h"

#include <torch/torch.h>

#include "data/pair_stream.h"
#include "model/shared_prefix.h"

namespace motif::train {

std::vector<Scored> scores_from_logits(const at::Tensor& logits, const BatchBuilder& builder) {
  auto l = logits.to(at::kDouble);
  auto l0 = l.select(1, builder.digit_id(0)).contiguous();
  auto l1 = l.select(1, builder.digit_id(1)).contiguous();
  std::vector<Scored> out(static_cast<size_t>(l.size(0)));
  for (int64_t b = 0; b < l.size(0); ++b) {
    const double a = l0.data_ptr<double>()[b], c = l1.data_ptr<double>()[b];
    out[static_cast<size_t>(b)] = {p1_from_logits(a, c), c - a};
  }
  return out;
}

std::vector<Scored> score_batch(model::Llava& model, const BatchBuilder& builder, const Batch& batch) {
  at::NoGradGuard no_grad;
  model::LlavaInputs in = batch.inputs;
  in.labels = at::Tensor();  // scoring needs no loss
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.logit_positions = batch.answer_positions.unsqueeze(1);                  // (B, 1)
  return scores_from_logits(model->forward(in, opts).logits.squeeze(1), builder);
}

std::vector<Scored> score_group_batch(model::Llava& model, const BatchBuilder& builder, const GroupBatch& batch) {
  at::NoGradGuard no_grad;
  return scores_from_logits(model::forward_shared_prefix(*model, batch.inputs).logits, builder);
}

std::vector<EvalRecord> evaluate_shards(model::Llava& model, const BatchBuilder& builder,
                                        const std::string& shards, const std::string& split,
                                        int64_t batch_size, int64_t max_items,
                                        const std::function<void(int64_t, int64_t)>& progress,
                                        bool shared_prefix) {
  data::PairStreamOptions opts;
  opts.split = split;
  opts.shuffle = false;
  opts.even_split = false;
  opts.mode = shared_prefix ? data::StreamMode::kGroups : data::StreamMode::kPairs;
  data::PairStream stream(shards, opts);
  stream.start_epoch(0);
  int64_t total = 0;
  if (shared_prefix) {
    total = stream.total_pairs();
  } else {
    total = stream.size();
  }
  if (max_items > 0) total = std::min(total, max_items);
  std::vector<EvalRecord> records;
  std::vector<Example> examples;
  auto flush = [&] {
    if (examples.empty()) return;
    const auto scored = shared_prefix ? score_group_batch(model, builder, build_group_batch(builder, group_by_demo(examples)))
                                      : score_batch(model, builder, builder.build(examples));
    for (size_t i = 0; i < examples.size(); ++i) {
      records.push_back({examples[i].category, examples[i].label, scored[i].p1, examples[i].agent,
                         examples[i].split});
    }
    examples.clear();
    if (progress) progress(static_cast<int64_t>(records.size()), total);
  };
  auto pending = [&] { return static_cast<int64_t>(records.size() + examples.size()); };
  while (pending() < total) {
    if (shared_prefix) {
      auto group = stream.next_group();
      if (!group) break;
      for (const auto& info : group->pairs) {
        if (pending() == total) break;
        examples.push_back({group->image, info.task, info.motion, info.label, info.category, info.agent,
                            info.split, info.demo_id});
      }
    } else {
      auto pair = stream.next_pair();
      if (!pair) break;
      examples.push_back({pair->image, pair->info.task, pair->info.motion, pair->info.label,
                          pair->info.category, pair->info.agent, pair->info.split, pair->info.demo_id});
    }
    if (static_cast<int64_t>(examples.size()) >= batch_size) flush();
  }
  flush();
  return records;
}

}  // namespace motif::train
