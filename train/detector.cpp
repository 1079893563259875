#include "train/detector.h"

#include <torch/torch.h>

#include "data/pair_stream.h"
#include "train/feature_cache.h"

namespace motif::train {

std::vector<Scored> score_batch(model::Llava& model, const BatchBuilder& builder, const Batch& batch) {
  at::NoGradGuard no_grad;
  model::LlavaInputs in = batch.inputs;
  in.labels = at::Tensor();  // scoring needs no loss
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.logit_positions = batch.answer_positions.unsqueeze(1);                  // (B, 1)
  auto logits = model->forward(in, opts).logits.squeeze(1).to(at::kDouble);    // (B, V)
  auto l0 = logits.select(1, builder.digit_id(0));
  auto l1 = logits.select(1, builder.digit_id(1));
  std::vector<Scored> out(static_cast<size_t>(logits.size(0)));
  for (int64_t b = 0; b < logits.size(0); ++b) {
    const double a = l0[b].item<double>(), c = l1[b].item<double>();
    out[static_cast<size_t>(b)] = {p1_from_logits(a, c), c - a};
  }
  return out;
}

std::vector<EvalRecord> evaluate_shards(model::Llava& model, const BatchBuilder& builder,
                                        const std::string& shards, const std::string& split,
                                        int64_t batch_size, int64_t max_items,
                                        const std::function<void(int64_t, int64_t)>& progress,
                                        const data::FeatureCachePolicy& features) {
  data::PairStreamOptions opts;
  opts.split = split;
  opts.shuffle = false;
  opts.even_split = false;
  opts.mode = data::StreamMode::kPairs;
  opts.features = features;
  data::PairStream stream(shards, opts);
  stream.start_epoch(0);
  int64_t total = stream.size();
  if (max_items > 0) total = std::min(total, max_items);
  std::vector<EvalRecord> records;
  std::vector<Example> examples;
  auto flush = [&] {
    if (examples.empty()) return;
    auto scored = score_batch(model, builder, builder.build(examples));
    for (size_t i = 0; i < examples.size(); ++i) {
      records.push_back({examples[i].category, examples[i].label, scored[i].p1, examples[i].agent,
                         examples[i].split});
    }
    examples.clear();
    if (progress) progress(static_cast<int64_t>(records.size()), total);
  };
  while (static_cast<int64_t>(records.size() + examples.size()) < total) {
    auto pair = stream.next_pair();
    if (!pair) break;
    examples.push_back(example_from(*pair));
    if (static_cast<int64_t>(examples.size()) == batch_size) flush();
  }
  flush();
  return records;
}

}  // namespace motif::train
