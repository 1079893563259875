#include "sweep/sweep_report.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "eval/plot.h"

namespace motif::sweep {
namespace {

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::optional<double> optional_from(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || j.at(key).is_null()) return std::nullopt;
  return j.at(key).get<double>();
}

nlohmann::json summary_json(const std::optional<eval::SeedSummary>& s) {
  if (!s) return nullptr;
  return {{"mean", s->mean}, {"std", optional_json(s->std)}, {"n", s->n}};
}

// Mean/std over seeds of each table column.
nlohmann::json cell_summary(const SweepCellResult& c) {
  nlohmann::json out;
  const auto column = [&](bool val, bool precision) {
    std::vector<std::optional<double>> v;
    for (const auto& s : c.seeds) {
      const eval::Scores& sc = val ? s.result.val : s.result.test;
      v.push_back(precision ? sc.precision : sc.recall);
    }
    return summary_json(eval::summarize_seeds(v));
  };
  out["val_precision"] = column(true, true);
  out["val_recall"] = column(true, false);
  out["test_precision"] = column(false, true);
  out["test_recall"] = column(false, false);
  return out;
}

nlohmann::json cells_json(const std::vector<SweepCellResult>& cells) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& c : cells) {
    nlohmann::json seeds = nlohmann::json::array();
    for (const auto& s : c.seeds) {
      seeds.push_back({{"seed", s.seed},
                       {"val", scores_to_json(s.result.val)},
                       {"test", scores_to_json(s.result.test)},
                       {"val_pairs", s.val_n},
                       {"test_pairs", s.test_n}});
    }
    arr.push_back({{"name", c.name},
                   {"folder", "cells/" + c.folder},
                   {"human", c.human},
                   {"human_demos", c.human_demos},
                   {"robot_demos", c.robot_demos},
                   {"representation", c.representation},
                   {"seeds", seeds},
                   {"summary", cell_summary(c)}});
  }
  return arr;
}

nlohmann::json description_json(const SweepDescription& d) {
  return {{"config", d.config_file}, {"base_config", d.base_config}, {"data", d.data},
          {"shards", d.shards}, {"eval", d.eval}};
}

std::string seeds_note(const std::vector<SweepCellResult>& cells) {
  size_t most = 0;
  for (const auto& c : cells) most = std::max(most, c.seeds.size());
  return most <= 1 ? "one training seed per row" : fmt::format("mean ± sample std over {} training seeds", most);
}

std::string setup_lines(const SweepDescription& d) {
  return fmt::format(
      "- sweep config: `{}`; base training config: `{}`\n- data: {}\n- shards: {}\n- evaluation: {}\n",
      d.config_file, d.base_config, d.data, d.shards, d.eval);
}

}  // namespace

nlohmann::json scores_to_json(const eval::Scores& s) {
  return {{"precision", optional_json(s.precision)},
          {"recall", optional_json(s.recall)},
          {"f1", optional_json(s.f1)},
          {"accuracy", optional_json(s.accuracy)}};
}

eval::Scores scores_from_json(const nlohmann::json& j) {
  eval::Scores s;
  s.precision = optional_from(j, "precision");
  s.recall = optional_from(j, "recall");
  s.f1 = optional_from(j, "f1");
  s.accuracy = optional_from(j, "accuracy");
  return s;
}

std::vector<std::string> write_cotrain_report(const std::vector<SweepCellResult>& cells,
                                              const SweepDescription& description,
                                              const std::string& sweep_dir) {
  std::vector<eval::SweepCell> table;
  for (const auto& c : cells) {
    eval::SweepCell cell;
    cell.name = c.name;
    cell.with_human = c.human;
    cell.robot_demos = c.robot_demos;
    for (const auto& s : c.seeds) cell.seeds.push_back(s.result);
    table.push_back(cell);
  }
  std::string md = "# Co-training with human demonstrations\n\n";
  md += fmt::format(
      "Overall (micro) precision and recall of the detector trained on each mix of human and robot "
      "demonstrations, {}. Every row is evaluated on the same full val and test pairs; the robot "
      "subsets are nested (the 20 lie inside the 50, inside the 100).\n\n",
      seeds_note(cells));
  md += eval::sweep_markdown(table);
  md += "\n| training data | human demos | robot demos |\n| :--- | ---: | ---: |\n";
  for (const auto& c : cells) md += fmt::format("| {} | {} | {} |\n", c.name, c.human_demos, c.robot_demos);
  md += "\n" + setup_lines(description);
  const auto paths = report_paths(true, sweep_dir);
  const std::string &md_path = paths[0], &json_path = paths[1], &val_png = paths[2], &test_png = paths[3];
  write_text_atomically(md_path, md);
  nlohmann::json j = {{"kind", "cotrain"}, {"setup", description_json(description)}, {"cells", cells_json(cells)}};
  write_text_atomically(json_path, j.dump(2) + "\n");
  eval::plot_sweep(table, "val", val_png);
  eval::plot_sweep(table, "test", test_png);
  return paths;
}

std::vector<std::string> report_paths(bool cotrain, const std::string& sweep_dir) {
  if (cotrain) {
    return {sweep_dir + "/cotrain.md", sweep_dir + "/cotrain.json", sweep_dir + "/cotrain_val.png",
            sweep_dir + "/cotrain_test.png"};
  }
  return {sweep_dir + "/representations.md", sweep_dir + "/representations.json"};
}

std::vector<std::string> write_representation_report(const std::vector<SweepCellResult>& cells,
                                                     const SweepDescription& description,
                                                     const std::string& sweep_dir) {
  std::vector<eval::ResultRow> rows;
  for (const auto& c : cells) {
    eval::ResultRow row{c.name, {}};
    for (const auto& s : c.seeds) row.seeds.push_back(s.result);
    rows.push_back(row);
  }
  std::string md = "# Motion representations\n\n";
  md += fmt::format(
      "Overall (micro) precision and recall of the detector trained on each motion representation "
      "(all human and robot training demos), {}. Rows of the paper's table that were not run show "
      "—.\n\n",
      seeds_note(cells));
  md += eval::representation_markdown(rows);
  md += "\n" + setup_lines(description);
  const auto paths = report_paths(false, sweep_dir);
  const std::string &md_path = paths[0], &json_path = paths[1];
  write_text_atomically(md_path, md);
  nlohmann::json j = {{"kind", "representations"}, {"setup", description_json(description)},
                      {"cells", cells_json(cells)}};
  write_text_atomically(json_path, j.dump(2) + "\n");
  return paths;
}

}  // namespace motif::sweep
