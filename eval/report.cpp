#include "eval/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"

namespace motif::eval {
namespace {

constexpr const char* kNa = "—";  // em dash: undefined in Markdown

std::string format_value(double v, const TableStyle& style) {
  if (style.percent) return fmt::format("{:.{}f}", 100.0 * v, std::max(style.decimals - 2, 0));
  return fmt::format("{:.{}f}", v, std::max(style.decimals, 0));
}

std::string format_optional(const std::optional<double>& v, const TableStyle& style) {
  return v ? format_value(*v, style) : std::string(kNa);
}

std::string markdown_row(const std::vector<std::string>& cells) {
  std::string out = "|";
  for (const auto& c : cells) out += " " + c + " |";
  return out + "\n";
}

// Header row plus the alignment row: first column left, the others right.
std::string markdown_header(const std::vector<std::string>& names) {
  std::string out = markdown_row(names);
  out += "|";
  for (size_t i = 0; i < names.size(); ++i) out += i == 0 ? " :--- |" : " ---: |";
  return out + "\n";
}

std::string csv_optional(const std::optional<double>& v) { return v ? fmt::format("{}", *v) : ""; }

std::vector<std::string> score_cells(const Scores& s, const TableStyle& style) {
  return {format_optional(s.precision, style), format_optional(s.recall, style),
          format_optional(s.f1, style), format_optional(s.accuracy, style)};
}

std::vector<std::string> count_cells(const Confusion& c) {
  return {fmt::format("{}", c.n()), fmt::format("{}", c.tp), fmt::format("{}", c.fp),
          fmt::format("{}", c.tn), fmt::format("{}", c.fn)};
}

nlohmann::json json_optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json json_entry(const std::optional<Confusion>& c, const Scores& s) {
  nlohmann::json j;
  const auto count = [&](int64_t Confusion::*field) {
    return c ? nlohmann::json((*c).*field) : nlohmann::json(nullptr);
  };
  j["n"] = c ? nlohmann::json(c->n()) : nlohmann::json(nullptr);
  j["tp"] = count(&Confusion::tp);
  j["fp"] = count(&Confusion::fp);
  j["tn"] = count(&Confusion::tn);
  j["fn"] = count(&Confusion::fn);
  j["precision"] = json_optional(s.precision);
  j["recall"] = json_optional(s.recall);
  j["f1"] = json_optional(s.f1);
  j["accuracy"] = json_optional(s.accuracy);
  return j;
}

std::vector<std::string> seed_cells(const std::vector<SeedResult>& seeds, const TableStyle& style) {
  std::vector<std::optional<double>> vp, vr, tp, tr;
  for (const auto& s : seeds) {
    vp.push_back(s.val.precision);
    vr.push_back(s.val.recall);
    tp.push_back(s.test.precision);
    tr.push_back(s.test.recall);
  }
  return {format_summary(summarize_seeds(vp), style), format_summary(summarize_seeds(vr), style),
          format_summary(summarize_seeds(tp), style), format_summary(summarize_seeds(tr), style)};
}

}  // namespace

std::string markdown_cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}


std::string metrics_markdown(const MetricsTable& table, const TableStyle& style) {
  std::string out = markdown_header(
      {"task", "n", "TP", "FP", "TN", "FN", "precision", "recall", "F1", "accuracy"});
  const auto add_row = [&](const std::string& name, std::vector<std::string> counts,
                           const Scores& s) {
    std::vector<std::string> cells{markdown_cell(name)};
    cells.insert(cells.end(), counts.begin(), counts.end());
    const auto scores = score_cells(s, style);
    cells.insert(cells.end(), scores.begin(), scores.end());
    out += markdown_row(cells);
  };
  for (const auto& c : table.per_task) add_row(c.category, count_cells(c.counts), c.scores);
  add_row("overall (micro)", count_cells(table.overall.counts), table.overall.scores);
  add_row("macro", std::vector<std::string>(5, kNa), table.macro.mean);
  const MacroScores& m = table.macro;
  out += fmt::format(
      "\nDecision: {}. Micro = scores of the pooled counts. Macro = unweighted mean over the "
      "categories where the value is defined (precision {}/{}, recall {}/{}, F1 {}/{}, accuracy "
      "{}/{}). {} = undefined (zero denominator).\n",
      table.rule, m.precision_categories, m.total_categories, m.recall_categories,
      m.total_categories, m.f1_categories, m.total_categories, m.accuracy_categories,
      m.total_categories, kNa);
  return out;
}

std::string metrics_csv(const MetricsTable& table) {
  std::string out = "row,n,tp,fp,tn,fn,precision,recall,f1,accuracy\n";
  const auto add_row = [&](const std::string& name, const std::optional<Confusion>& c,
                           const Scores& s) {
    std::string counts = ",,,,";
    if (c) counts = fmt::format("{},{},{},{},{}", c->n(), c->tp, c->fp, c->tn, c->fn);
    out += fmt::format("{},{},{},{},{},{}\n", csv_field(name), counts, csv_optional(s.precision),
                       csv_optional(s.recall), csv_optional(s.f1), csv_optional(s.accuracy));
  };
  for (const auto& c : table.per_task) add_row(c.category, c.counts, c.scores);
  add_row("overall", table.overall.counts, table.overall.scores);
  add_row("macro", std::nullopt, table.macro.mean);
  return out;
}

nlohmann::json metrics_json(const MetricsTable& table) {
  nlohmann::json j;
  j["rule"] = table.rule;
  j["overall"] = json_entry(table.overall.counts, table.overall.scores);
  nlohmann::json macro = json_entry(std::nullopt, table.macro.mean);
  macro["categories"] = {{"precision", table.macro.precision_categories},
                         {"recall", table.macro.recall_categories},
                         {"f1", table.macro.f1_categories},
                         {"accuracy", table.macro.accuracy_categories},
                         {"total", table.macro.total_categories}};
  j["macro"] = macro;
  j["per_task"] = nlohmann::json::object();
  for (const auto& c : table.per_task) j["per_task"][c.category] = json_entry(c.counts, c.scores);
  return j;
}

void write_metrics_reports(const MetricsTable& table, const std::string& path_stem) {
  MOTIF_CHECK(!path_stem.empty(), "metrics report: empty output path stem");
  write_text_atomically(path_stem + ".md", metrics_markdown(table));
  write_text_atomically(path_stem + ".csv", metrics_csv(table));
  write_text_atomically(path_stem + ".json", metrics_json(table).dump(2) + "\n");
}

std::optional<SeedSummary> summarize_seeds(const std::vector<std::optional<double>>& values) {
  std::vector<double> defined;
  for (const auto& v : values) {
    if (v) defined.push_back(*v);
  }
  if (defined.empty()) return std::nullopt;
  SeedSummary s;
  s.n = static_cast<int>(defined.size());
  double sum = 0.0;
  for (double v : defined) sum += v;
  s.mean = sum / s.n;
  if (s.n >= 2) {
    double sq = 0.0;
    for (double v : defined) sq += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(sq / (s.n - 1));
  }
  return s;
}

std::string format_summary(const std::optional<SeedSummary>& s, const TableStyle& style) {
  if (!s) return kNa;
  if (!s->std) return format_value(s->mean, style);
  return fmt::format("{} ± {}", format_value(s->mean, style), format_value(*s->std, style));
}

std::string seed_table_markdown(const std::string& first_header,
                                const std::vector<ResultRow>& rows,
                                const TableStyle& style) {
  std::string out = markdown_header(
      {markdown_cell(first_header), "val precision", "val recall", "test precision",
       "test recall"});
  for (const auto& row : rows) {
    std::vector<std::string> cells{markdown_cell(row.name)};
    const auto values = seed_cells(row.seeds, style);
    cells.insert(cells.end(), values.begin(), values.end());
    out += markdown_row(cells);
  }
  return out;
}

std::string sweep_markdown(const std::vector<SweepCell>& cells, const TableStyle& style) {
  std::vector<ResultRow> rows;
  for (const auto& c : cells) rows.push_back({c.name, c.seeds});
  return seed_table_markdown("training data", rows, style);
}

const std::vector<std::string>& representation_names() {
  static const std::vector<std::string> names{"raw",          "storyboard-2", "storyboard-4",
                                              "storyboard-9", "flow",         "traj"};
  return names;
}

std::string representation_markdown(const std::vector<ResultRow>& rows, const TableStyle& style) {
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t k = i + 1; k < rows.size(); ++k) {
      MOTIF_CHECK(rows[i].name != rows[k].name,
                  "representation table: row '{}' given twice (rows {} and {})", rows[i].name, i,
                  k);
    }
  }
  const auto& names = representation_names();
  std::vector<ResultRow> ordered;
  for (const auto& name : names) {
    const auto it = std::find_if(rows.begin(), rows.end(),
                                 [&](const ResultRow& r) { return r.name == name; });
    ordered.push_back(it != rows.end() ? *it : ResultRow{name, {}});
  }
  for (const auto& r : rows) {
    if (std::find(names.begin(), names.end(), r.name) == names.end()) ordered.push_back(r);
  }
  return seed_table_markdown("representation", ordered, style);
}

std::string predictions_csv(const std::vector<EvalRecord>& records, const DecisionRule& rule) {
  std::string out = "demo,agent,category,task,motion,label,p1,logit_diff,decision\n";
  for (const auto& r : records) {
    out += fmt::format("{},{},{},{},{},{},{:.17g},{:.17g},{}\n", csv_field(r.demo_id), csv_field(r.agent),
                       csv_field(r.category), csv_field(r.task), csv_field(r.motion), r.label, r.p1, r.logit_diff,
                       rule.decide(r.p1));
  }
  return out;
}

nlohmann::json pr_curve_json(const std::vector<PrPoint>& curve) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : curve) {
    points.push_back({{"threshold", p.threshold}, {"precision", p.precision}, {"recall", p.recall},
                      {"tp", p.tp}, {"fp", p.fp}, {"fn", p.fn}});
  }
  const auto ap = average_precision(curve);
  return {{"average_precision", ap ? nlohmann::json(*ap) : nlohmann::json()}, {"points", points}};
}

}  // namespace motif::eval
