#include "eval/in_run_evaluator.h"

#include <chrono>

#include "common/log.h"
#include "eval/detector.h"
#include "eval/metrics.h"

namespace motif::eval {
namespace {

std::optional<double> pick_metric(const MetricsTable& table, train::EvalMetric metric) {
  const auto& sc = table.overall.scores;
  if (metric == train::EvalMetric::kPrecision) return sc.precision;
  if (metric == train::EvalMetric::kRecall) return sc.recall;
  if (metric == train::EvalMetric::kAccuracy) return sc.accuracy;
  return sc.f1;
}

}  // namespace

train::InRunEvaluator shard_evaluator() {
  return [](train::Session& session, const data::FeatureCachePolicy& features, int64_t step) -> std::optional<train::EvalOutcome> {
    const auto& cfg = session.config;
    const auto t0 = std::chrono::steady_clock::now();
    auto records = evaluate_shards(session.model, *session.builder, cfg.data.shards, cfg.eval.split,
                                   cfg.eval.batch_size, cfg.eval.max_items, {}, features, cfg.eval.shared_prefix,
                                   session.world);
    if (records.empty()) {
      log_warn("eval: no \"{}\" pairs in {}; skipped", cfg.eval.split, cfg.data.shards);
      return std::nullopt;
    }
    const auto table = compute_metrics(records, DecisionRule::argmax());
    auto fmt_opt = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("n/a"); };
    const auto& sc = table.overall.scores;
    log_info("eval {} @ step {}: precision {} recall {} f1 {} accuracy {} (n={}, {:.1f}s)", cfg.eval.split, step,
             fmt_opt(sc.precision), fmt_opt(sc.recall), fmt_opt(sc.f1), fmt_opt(sc.accuracy), table.overall.counts.n(),
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    auto opt_json = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
    train::EvalOutcome out;
    out.metric = pick_metric(table, cfg.eval.metric);
    out.record = {{"eval_split", cfg.eval.split},          {"eval_precision", opt_json(sc.precision)},
                  {"eval_recall", opt_json(sc.recall)},     {"eval_f1", opt_json(sc.f1)},
                  {"eval_accuracy", opt_json(sc.accuracy)}, {"eval_n", table.overall.counts.n()}};
    return out;
  };
}

}  // namespace motif::eval
