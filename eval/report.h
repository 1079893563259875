// Reports of MotIF evaluation results: the per-task table in the paper's layout (Markdown, CSV,
// JSON), the co-training sweep table and the motion-representation table.
//
// Usage:
//   MetricsTable t = compute_metrics(records, DecisionRule::argmax(), tasks);
//   write_metrics_reports(t, "runs/x/eval_val");  // eval_val.md, eval_val.csv, eval_val.json
//   write_text_atomically("runs/sweep.md", sweep_markdown(cells));
//
// Undefined values: "—" in Markdown, an empty field in CSV, null in JSON.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.h"

namespace motif::eval {

// One Markdown table cell: '|' escaped, newlines as spaces.
std::string markdown_cell(const std::string& text);
// One CSV field, quoted (with "" for ") when it holds a comma, quote or newline.
std::string csv_field(const std::string& text);

struct TableStyle {
  int decimals = 3;      // digits after the point
  bool percent = false;  // show 0.912 as 91.2 (with decimals - 2 digits, at least 0)
};

// Rows: each task category, "overall (micro)", "macro"; columns: n, TP, FP, TN, FN, precision,
// recall, F1, accuracy. The macro row has no counts; a note under the table says how many
// categories entered each macro mean.
std::string metrics_markdown(const MetricsTable& table, const TableStyle& style = {});

// Header: row,n,tp,fp,tn,fn,precision,recall,f1,accuracy; rows as in Markdown ("overall",
// "macro"); full precision numbers; undefined values and the macro counts are empty fields.
std::string metrics_csv(const MetricsTable& table);

// {"rule": ..., "overall": {...}, "macro": {...}, "per_task": {"<category>": {...}}}; each entry
// has n, tp, fp, tn, fn, precision, recall, f1, accuracy (macro counts are null, and macro adds
// "categories": {"precision": k, ..., "total": m}). Undefined values are null.
nlohmann::json metrics_json(const MetricsTable& table);

// Writes <stem>.md, <stem>.csv and <stem>.json, each atomically.
void write_metrics_reports(const MetricsTable& table, const std::string& path_stem);

// One row per evaluated pair, in evaluation order:
// demo,agent,category,task,motion,label,p1,logit_diff,decision (decision under `rule`; full precision).
std::string predictions_csv(const std::vector<EvalRecord>& records, const DecisionRule& rule);

// {"average_precision": AP (null for an empty curve), "points": [{"threshold", "precision",
// "recall", "tp", "fp", "fn"}, ...]} in the curve's order.
nlohmann::json pr_curve_json(const std::vector<PrPoint>& curve);

// ---- seed-aggregated tables ---------------------------------------------------------------

// Overall (micro) scores of one training seed on the two evaluation splits.
struct SeedResult {
  Scores val;
  Scores test;
};

// Mean and spread of one metric over seeds, ignoring seeds where it is undefined.
struct SeedSummary {
  double mean = 0.0;
  std::optional<double> std;  // sample standard deviation (n - 1); empty with one value
  int n = 0;                  // seeds with a defined value
};

// Empty when no value is defined.
std::optional<SeedSummary> summarize_seeds(const std::vector<std::optional<double>>& values);

// "0.912" for one seed, "0.912 ± 0.013" for several, "—" when undefined.
std::string format_summary(const std::optional<SeedSummary>& s, const TableStyle& style = {});

// One row of a seed table: a named training configuration with one result per seed.
struct ResultRow {
  std::string name;
  std::vector<SeedResult> seeds;
};

// One cell of the co-training sweep. The name is the row label ("human only", "robot 20",
// "human + robot 20"); with_human and robot_demos place it on the sweep plot.
struct SweepCell {
  std::string name;
  bool with_human = true;
  int robot_demos = 0;  // 0 / 20 / 50 / 100
  std::vector<SeedResult> seeds;
};

// | <first_header> | val precision | val recall | test precision | test recall |, rows in order.
std::string seed_table_markdown(const std::string& first_header,
                                const std::vector<ResultRow>& rows,
                                const TableStyle& style = {});

// Sweep table: rows = cells in the given order.
std::string sweep_markdown(const std::vector<SweepCell>& cells, const TableStyle& style = {});

// The motion representations of the paper, in table order.
const std::vector<std::string>& representation_names();  // raw, storyboard-2/4/9, flow, traj

// Representation table: the rows of representation_names() first (a missing one is a row of
// "—"), then rows with other names in the given order. Two rows with one name is an error.
std::string representation_markdown(const std::vector<ResultRow>& rows,
                                    const TableStyle& style = {});

}  // namespace motif::eval
