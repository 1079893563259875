#include "eval/detector.h"

#include <cstring>

#include <c10/core/InferenceMode.h>

#include <torch/torch.h>

#include "common/error.h"
#include "common/log.h"
#include "common/memory_usage.h"
#include "data/pair_stream.h"
#include "model/shared_prefix.h"
#include "train/feature_cache.h"

namespace motif::eval {

std::vector<Scored> score_answer_logits(const at::Tensor& answer_logits, int64_t zero_id, int64_t one_id) {
  MOTIF_CHECK(answer_logits.dim() == 2, "answer logits: expected [B, V], got {} dims", answer_logits.dim());
  const int64_t vocab = answer_logits.size(1);
  MOTIF_CHECK(zero_id >= 0 && zero_id < vocab && one_id >= 0 && one_id < vocab,
              "answer logits: digit ids {} / {} outside the vocabulary of {}", zero_id, one_id, vocab);
  const auto pair = answer_logits.index_select(1, at::tensor({zero_id, one_id}, at::kLong))
                        .to(at::kDouble)
                        .contiguous();  // (B, 2)
  const double* v = pair.data_ptr<double>();
  std::vector<Scored> out(static_cast<size_t>(pair.size(0)));
  for (size_t b = 0; b < out.size(); ++b) {
    const double l0 = v[2 * b], l1 = v[2 * b + 1];
    out[b] = {p1_from_logits(l0, l1), l1 - l0};
  }
  return out;
}

std::vector<Scored> score_batch(model::Llava& model, const train::BatchBuilder& builder, const train::Batch& batch) {
  c10::InferenceMode inference;  // no autograd bookkeeping at all (version counters, views)
  model::LlavaInputs in = batch.inputs;
  in.labels = at::Tensor();  // scoring needs no loss
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.logit_positions = batch.answer_positions.unsqueeze(1);   // (B, 1)
  const auto logits = model->forward(in, opts).logits.squeeze(1);  // (B, V)
  trace_memory("a scored batch");
  return score_answer_logits(logits, builder.digit_id(0), builder.digit_id(1));
}

std::vector<Scored> score_group_batch(model::Llava& model, const train::BatchBuilder& builder, const train::GroupBatch& batch) {
  c10::InferenceMode inference;
  const auto logits = model::forward_shared_prefix(*model, batch.inputs).logits;  // (R, V)
  trace_memory("a scored group batch");
  return score_answer_logits(logits, builder.digit_id(0), builder.digit_id(1));
}

std::vector<Scored> score_examples(model::Llava& model, const train::BatchBuilder& builder,
                                   const std::vector<train::Example>& examples, int64_t batch_size,
                                   const std::function<void(int64_t, int64_t)>& progress, bool shared_prefix) {
  MOTIF_CHECK(batch_size > 0, "batch size must be positive, got {}", batch_size);
  std::vector<Scored> out;
  out.reserve(examples.size());
  const auto total = static_cast<int64_t>(examples.size());
  for (int64_t from = 0; from < total; from += batch_size) {
    const std::vector<train::Example> chunk(examples.begin() + from,
                                     examples.begin() + std::min(total, from + batch_size));
    const auto scored = shared_prefix
                            ? score_group_batch(model, builder, train::build_group_batch(builder, train::group_by_demo(chunk)))
                            : score_batch(model, builder, builder.build(chunk));
    out.insert(out.end(), scored.begin(), scored.end());
    if (progress) progress(static_cast<int64_t>(out.size()), total);
  }
  return out;
}

namespace {

// Every rank's scored ranges into every rank's records (exact: doubles travel as their bytes).
void gather_scores(distributed::ProcessGroup& group, const std::vector<std::pair<size_t, size_t>>& mine,
                   std::vector<EvalRecord>& records) {
  std::string bytes;
  auto put = [&](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (const auto& [first, last] : mine) {
    for (size_t i = first; i < last; ++i) put(static_cast<uint64_t>(i)), put(records[i].p1), put(records[i].logit_diff);
  }
  constexpr size_t kEntry = sizeof(uint64_t) + 2 * sizeof(double);
  size_t filled = 0;
  for (const auto& theirs : group.all_gather_bytes("eval/scores", bytes)) {
    MOTIF_CHECK(theirs.size() % kEntry == 0, "gathered scores: {} bytes is not a whole number of entries", theirs.size());
    for (size_t at = 0; at < theirs.size(); at += kEntry, ++filled) {
      uint64_t i;
      std::memcpy(&i, theirs.data() + at, sizeof i);
      MOTIF_CHECK(i < records.size(), "gathered scores: record {} of {}", i, records.size());
      std::memcpy(&records[i].p1, theirs.data() + at + sizeof i, sizeof(double));
      std::memcpy(&records[i].logit_diff, theirs.data() + at + sizeof i + sizeof(double), sizeof(double));
    }
  }
  MOTIF_CHECK(filled == records.size(), "gathered scores for {} of {} records", filled, records.size());
}

}  // namespace

std::vector<EvalRecord> evaluate_shards(model::Llava& model, const train::BatchBuilder& builder,
                                        const std::string& shards, const std::string& split,
                                        int64_t batch_size, int64_t max_items,
                                        const std::function<void(int64_t, int64_t)>& progress,
                                        const data::FeatureCachePolicy& features, bool shared_prefix,
                                        distributed::ProcessGroup* world_group) {
  data::PairStreamOptions opts;
  opts.split = split;
  opts.shuffle = false;
  opts.even_split = false;
  opts.mode = shared_prefix ? data::StreamMode::kGroups : data::StreamMode::kPairs;
  opts.features = features;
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
  std::vector<train::Example> examples;
  const int rank = world_group != nullptr ? world_group->rank() : 0;
  const int world = world_group != nullptr ? world_group->size() : 1;
  int64_t batch_index = 0;
  std::vector<std::pair<size_t, size_t>> mine;  // [first, last) record ranges this rank scored
  auto flush = [&] {
    if (examples.empty()) return;
    const bool ours = batch_index++ % world == rank;
    std::vector<Scored> scored(examples.size());
    if (ours) {
      scored = shared_prefix ? score_group_batch(model, builder, train::build_group_batch(builder, train::group_by_demo(examples)))
                             : score_batch(model, builder, builder.build(examples));
      mine.emplace_back(records.size(), records.size() + examples.size());
    }
    for (size_t i = 0; i < examples.size(); ++i) {
      const auto& ex = examples[i];
      records.push_back({ex.category, ex.label, scored[i].p1, ex.agent, ex.split, ex.demo_id, ex.task, ex.motion,
                         scored[i].logit_diff});
    }
    examples.clear();
    if (progress) progress(static_cast<int64_t>(records.size()), total);
  };
  auto pending = [&] { return static_cast<int64_t>(records.size() + examples.size()); };
  while (pending() < total) {
    if (shared_prefix) {
      auto group = stream.next_group();
      if (!group) break;
      for (size_t k = 0; k < group->pairs.size(); ++k) {
        if (pending() == total) break;
        examples.push_back(train::example_from(*group, k));
      }
    } else {
      auto pair = stream.next_pair();
      if (!pair) break;
      examples.push_back(train::example_from(*pair));
    }
    if (static_cast<int64_t>(examples.size()) >= batch_size) flush();
  }
  flush();
  if (world_group != nullptr) {
    size_t scored_here = 0;
    for (const auto& [first, last] : mine) scored_here += last - first;
    log_info("eval {}: rank {} of {} scored {} of {} pairs ({} of {} batches)", split, rank, world, scored_here,
             records.size(), mine.size(), batch_index);
    gather_scores(*world_group, mine, records);
  }
  return records;
}

}  // namespace motif::eval
