#include "eval/evaluation.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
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
    const std::string stem = req.out_dir + "/" + req.split;
    write_metrics_reports(table, stem);
    // Per agent (the co-training question), over the overall table's categories: a category an
    // agent has no pairs of is listed with zero counts and n/a scores.
    std::vector<std::string> categories;
    for (const auto& c : table.per_task) categories.push_back(c.category);
    for (const char* agent : {"human", "robot"}) {
      const auto subset = filter_records(records, "", agent);
      if (!subset.empty()) write_metrics_reports(compute_metrics(subset, rule, categories), stem + "_" + agent);
    }
    write_text_atomically(req.out_dir + "/predictions_" + req.split + ".csv", predictions_csv(records, rule));
    const auto curve = precision_recall_curve(records);
    write_text_atomically(req.out_dir + "/pr_" + req.split + ".json", pr_curve_json(curve).dump(2) + "\n");
    if (!curve.empty()) plot_pr_curve({{req.split, curve}}, req.out_dir + "/pr_" + req.split + ".png");
    log_info("eval {}: reports in {} ({}.{{md,csv,json}}, per agent {}_{{human,robot}}.*, predictions_{}.csv, "
             "pr_{}.json/.png)", req.split, req.out_dir, req.split, req.split, req.split, req.split);
  }
  return table;
}

}  // namespace motif::eval
