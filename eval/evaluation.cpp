#include "eval/evaluation.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "common/error.h"
#include "common/log.h"
#include "eval/detector.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "train/feature_cache.h"

namespace motif::eval {

MetricsTable run_evaluation(train::Session& session, const EvalRequest& req) {
  session.model->eval();
  if (session.adapter) session.adapter->set_training(false);
  const auto features = train::feature_cache_policy(session);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_report = t0;
  auto records = evaluate_shards(session.model, *session.builder, req.shards, req.split, req.batch_size,
                                 req.max_items, [&](int64_t done, int64_t total) {
                                   const auto now = std::chrono::steady_clock::now();
                                   if (now - last_report < std::chrono::seconds(2) && done < total) return;
                                   last_report = now;
                                   const double s = std::chrono::duration<double>(now - t0).count();
                                   log_info("eval {}: {}/{} pairs ({:.1f} pairs/s)", req.split, done, total,
                                            static_cast<double>(done) / std::max(s, 1e-9));
                                 }, features, req.shared_prefix);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("eval {}: scored {} pairs in {:.2f}s ({:.1f} pairs/s)", req.split, records.size(), seconds,
           static_cast<double>(records.size()) / std::max(seconds, 1e-9));
  if (records.empty()) {
    throw DataError(fmt::format("{}: no \"{}\" pairs to evaluate", req.shards, req.split));
  }
  const auto rule = req.threshold ? DecisionRule::threshold(*req.threshold) : DecisionRule::argmax();
  auto table = compute_metrics(records, rule);
  if (!req.out_dir.empty()) {
    std::filesystem::create_directories(req.out_dir);
    write_metrics_reports(table, req.out_dir + "/" + req.split);
    std::map<std::string, std::vector<PrPoint>> curves{{req.split, precision_recall_curve(records)}};
    if (!curves.begin()->second.empty()) plot_pr_curve(curves, req.out_dir + "/pr_" + req.split + ".png");
  }
  return table;
}

}  // namespace motif::eval
