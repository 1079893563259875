#include "eval/evaluation.h"

#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/staged_files.h"
#include "eval/detector.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "train/feature_cache.h"
#include "data/shard_inspect.h"
#include "processor/prompt.h"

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
                                 }, features, req.shared_prefix, req.group);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("eval {}: scored {} pairs in {:.2f}s ({:.1f} pairs/s)", req.split, records.size(), seconds,
           static_cast<double>(records.size()) / std::max(seconds, 1e-9));
  if (records.empty()) {
    throw DataError(fmt::format("{}: no \"{}\" pairs to evaluate", req.shards, req.split));
  }
  const auto rule = req.threshold ? DecisionRule::threshold(*req.threshold) : DecisionRule::argmax();
  EvalOutputs outputs;
  const bool writes = req.group == nullptr || req.group->rank() == 0;
  outputs.out_dir = writes ? req.out_dir : "";
  outputs.name = req.split;
  outputs.model_id = req.model_id;
  // Every category of the shard folder, in every split's tables (n/a where a split has none).
  for (const auto& item : data::inspect_shards(req.shards).pairs_per_category) outputs.categories.push_back(item.first);
  outputs.write_questions = true;
  const auto question = session.builder->settings().question;
  for (size_t i = 0; i < records.size(); ++i) {
    const auto& r = records[i];
    VqaAnswer a;
    a.question_id_json = std::to_string(i);
    a.prompt = processor::question_text(question, r.task, r.motion);
    a.image = r.demo_id + ".png";
    a.p1 = r.p1;
    a.logit_diff = r.logit_diff;
    a.decision = rule.decide(r.p1);
    outputs.answers.push_back(std::move(a));
  }
  auto table = report_evaluation(records, rule, outputs);
  return table;
}

MetricsTable report_evaluation(const std::vector<EvalRecord>& records, const DecisionRule& rule,
                               const EvalOutputs& o) {
  auto table = compute_metrics(records, rule, o.categories);
  if (o.out_dir.empty()) return table;
  // The split's files appear together or not at all (common/staged_files.h).
  StagedFiles staged(o.out_dir);
  write_metrics_reports(table, staged.path(o.name));  // NAME.md, NAME.csv, NAME.json
  // Per agent (the co-training question), over the overall table's categories: a category an
  // agent has no pairs of is listed with zero counts and n/a scores.
  std::vector<std::string> categories;
  for (const auto& c : table.per_task) categories.push_back(c.category);
  for (const char* agent : {"human", "robot"}) {
    const auto subset = filter_records(records, "", agent);
    if (!subset.empty()) write_metrics_reports(compute_metrics(subset, rule, categories), staged.path(o.name + "_" + agent));
  }
  write_text_atomically(staged.path("predictions_" + o.name + ".csv"), predictions_csv(records, rule));
  const auto curve = precision_recall_curve(records);
  write_text_atomically(staged.path("pr_" + o.name + ".json"), pr_curve_json(curve).dump(2) + "\n");
  if (!curve.empty()) plot_pr_curve({{o.name, curve}}, staged.path("pr_" + o.name + ".png"));
  if (!o.answers.empty()) {
    MOTIF_CHECK(o.answers.size() == records.size(), "{} answers for {} records", o.answers.size(), records.size());
    std::string answers, gt, questions;
    for (size_t i = 0; i < records.size(); ++i) {
      answers += vqa_answer_line(o.answers[i], o.model_id) + "\n";
      gt += vqa_gt_line(o.answers[i], records[i].label) + "\n";
      questions += vqa_question_line(o.answers[i]) + "\n";
    }
    write_text_atomically(staged.path("answers_" + o.name + ".jsonl"), answers);
    if (o.write_questions) {
      write_text_atomically(staged.path("gt_" + o.name + ".jsonl"), gt);
      write_text_atomically(staged.path("questions_" + o.name + ".jsonl"), questions);
    }
  }
  staged.commit();
  log_info("eval {}: reports in {} ({}.{{md,csv,json}}, per agent {}_{{human,robot}}.*, predictions_{}.csv, "
           "pr_{}.json/.png{})", o.name, o.out_dir, o.name, o.name, o.name, o.name,
           o.answers.empty() ? "" : fmt::format(", answers_{}.jsonl", o.name));
  return table;
}

}  // namespace motif::eval
