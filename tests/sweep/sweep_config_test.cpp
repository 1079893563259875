// Sweep YAML: strict errors naming the file and the key, paper cell order and names, and the
// co-training / representation reports (rows of the paper's tables, mean ± std over seeds, plots).
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"
#include "sweep/sweep_config.h"
#include "sweep/sweep_report.h"
#include "tests/support/test_support.h"

namespace motif::sweep {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr const char* kValid = R"(kind: cotrain
out: out/x
data: {synth: {human: 10, robot: 10}}
run: {config: configs/tiny.yaml}
cells:
  - {human: true, robot: 100}
  - {human: false, robot: 50}
  - {human: true, robot: 0}
  - {human: false, robot: 20}
  - {human: true, robot: 20}
  - {human: false, robot: 100}
  - {human: true, robot: 50}
)";

std::string write_yaml(const std::string& text) {
  const auto path = test::temp_dir("sweep_config") + "/sweep.yaml";
  write_text_atomically(path, text);
  return path;
}

// The ConfigError message of loading `text` (with overrides); fails the test when it loads.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {},
                     std::string* path_out = nullptr) {
  const auto path = write_yaml(text);
  if (path_out) *path_out = path;
  try {
    load_sweep_config(path, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError for:\n" << text;
  return "";
}

TEST(SweepConfig, CellsInPaperOrderWithPaperNames) {
  const auto c = load_sweep_config(write_yaml(kValid));
  std::vector<std::string> names, folders;
  for (const auto& cell : c.cells) {
    names.push_back(cell_display_name(cell));
    folders.push_back(cell_folder_name(cell));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"human only", "robot only 20", "robot only 50", "robot only 100",
                                             "human + robot 20", "human + robot 50", "human + robot 100"}));
  EXPECT_EQ(folders.front(), "human-only");
  EXPECT_EQ(folders.back(), "human-robot-100");
  EXPECT_EQ(c.seeds, (std::vector<uint64_t>{0}));
  EXPECT_EQ(c.eval.val_split, "val");
}

TEST(SweepConfig, OverridesApplyBeforeValidation) {
  const auto c = load_sweep_config(write_yaml(kValid), {"seeds=[3,4]", "run.overrides.train.max_steps=2", "out=o"});
  EXPECT_EQ(c.seeds, (std::vector<uint64_t>{3, 4}));
  EXPECT_EQ(c.out, "o");
  EXPECT_THAT(c.run.overrides, HasSubstr("max_steps: 2"));
}

TEST(SweepConfig, BadYamlNamesFileAndKey) {
  std::string path;
  std::string e = error_of(std::string(kValid) + "  - {human: true, robot: many}\n", {}, &path);
  EXPECT_THAT(e, HasSubstr(path));
  EXPECT_THAT(e, HasSubstr("cells[7].robot"));
  EXPECT_THAT(e, HasSubstr("many"));

  e = error_of(std::string(kValid) + "seedz: [1]\n", {}, &path);
  EXPECT_THAT(e, HasSubstr(path + ":"));
  EXPECT_THAT(e, HasSubstr("seedz: unknown key"));

  e = error_of("out: o\nrun: {config: c.yaml}\ncells: [{human: true, robot: 0}]\n", {}, &path);
  EXPECT_THAT(e, HasSubstr(path));
  EXPECT_THAT(e, HasSubstr("data"));

  e = error_of(std::string(kValid) + "  - {human: false, robot: 0}\n", {}, &path);
  EXPECT_THAT(e, HasSubstr("cells[7].robot"));

  e = error_of(std::string(kValid) + "  - {human: true, robot: 20}\n", {}, &path);
  EXPECT_THAT(e, HasSubstr("same cell (human + robot 20)"));

  e = error_of(kValid, {"shards.representation=storyboard-7"}, &path);
  EXPECT_THAT(e, HasSubstr("shards.representation"));
  EXPECT_THAT(e, HasSubstr("storyboard-7"));

  e = error_of(kValid, {"data.synth.humans=3"}, &path);
  EXPECT_THAT(e, HasSubstr("data.synth.humans: unknown key"));

  e = error_of(kValid, {"eval.adapter=last"}, &path);
  EXPECT_THAT(e, HasSubstr("eval.adapter: expected final or best, got \"last\""));

  e = error_of(kValid, {"kind=ablate"}, &path);
  EXPECT_THAT(e, HasSubstr("kind: expected cotrain or representations, got \"ablate\""));

  e = error_of(kValid, {"shards.negative_pool=other"}, &path);
  EXPECT_THAT(e, HasSubstr("shards.negative_pool: expected split or all, got \"other\""));

  e = error_of("kind: representations\nout: o\ndata: {synth: {human: 2, robot: 2}}\nrun: {config: c.yaml}\n"
               "cells: [{human: true, robot: 0}]\n",
               {}, &path);
  EXPECT_THAT(e, HasSubstr("cells: only for kind: cotrain"));

  e = error_of("kind: cotrain\nout: o\ndata: {synth: {human: 2, robot: 2}}\nrun: {config: c.yaml}\ncells: [{robot: 3}]\n",
               {}, &path);
  EXPECT_THAT(e, HasSubstr("cells[0].human"));
}

TEST(SweepConfig, RepresentationsDefaultToThePaperList) {
  const auto c = load_sweep_config(
      write_yaml("kind: representations\nout: o\ndata: {manifests: [m.json], root: r}\nrun: {config: c.yaml}\n"));
  EXPECT_EQ(c.representations,
            (std::vector<std::string>{"raw", "storyboard-2", "storyboard-4", "storyboard-9", "flow", "traj"}));
  EXPECT_EQ(c.data.manifests.at(0).path, "m.json");
  EXPECT_FALSE(c.data.manifests.at(0).split.has_value());
}

eval::Scores scores(double p, double r) {
  eval::Scores s;
  s.precision = p;
  s.recall = r;
  return s;
}

TEST(SweepReport, CotrainTableHasThePaperRowsWithSeedSpread) {
  std::vector<SweepCellResult> cells;
  const auto add = [&](const std::string& name, bool human, int robot) {
    SweepCellResult c;
    c.name = name;
    c.folder = name;
    c.human = human;
    c.human_demos = human ? 30 : 0;
    c.robot_demos = robot;
    for (uint64_t seed : {0, 1}) {
      SweepSeedResult s;
      s.seed = seed;
      s.result.val = scores(0.5 + 0.1 * static_cast<double>(seed), 0.6);
      s.result.test = scores(0.4, 0.3 + 0.2 * static_cast<double>(seed));
      c.seeds.push_back(s);
    }
    cells.push_back(c);
  };
  add("human only", true, 0);
  for (int n : {20, 50, 100}) add(fmt::format("robot only {}", n), false, n);
  for (int n : {20, 50, 100}) add(fmt::format("human + robot {}", n), true, n);
  const auto dir = test::temp_dir("sweep_report");
  const auto files = write_cotrain_report(cells, {"s.yaml", "configs/demo.yaml", "synth", "traj", "final"}, dir);
  ASSERT_EQ(files.size(), 4u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  const std::string md = read_text_file(dir + "/cotrain.md");
  EXPECT_THAT(md, HasSubstr("| training data | val precision | val recall | test precision | test recall |"));
  // Rows in the paper's order; val precision 0.5 / 0.6 over two seeds -> 0.550 ± 0.071.
  size_t at = 0;
  for (const auto& c : cells) {
    const auto row = md.find("| " + c.name + " | 0.550 ± 0.071 | 0.600 ± 0.000 | 0.400 ± 0.000 | 0.400 ± 0.141 |", at);
    ASSERT_NE(row, std::string::npos) << c.name << " in\n" << md;
    at = row + 1;
  }
  const auto j = nlohmann::json::parse(read_text_file(dir + "/cotrain.json"));
  ASSERT_EQ(j.at("cells").size(), 7u);
  EXPECT_EQ(j.at("cells")[3].at("robot_demos"), 100);
  EXPECT_NEAR(j.at("cells")[0].at("summary").at("val_precision").at("mean").get<double>(), 0.55, 1e-12);
}

TEST(SweepReport, RepresentationTableInPaperOrder) {
  std::vector<SweepCellResult> cells;
  for (const std::string rep : {"traj", "raw"}) {
    SweepCellResult c;
    c.name = rep;
    c.folder = rep;
    c.seeds.push_back({0, {scores(0.9, 0.8), scores(0.7, 0.6)}, 10, 10});
    cells.push_back(c);
  }
  const auto dir = test::temp_dir("sweep_report");
  write_representation_report(cells, {"s.yaml", "c.yaml", "synth", "per row", "final"}, dir);
  const std::string md = read_text_file(dir + "/representations.md");
  const auto raw = md.find("| raw | 0.900 | 0.800 | 0.700 | 0.600 |");
  const auto sb2 = md.find("| storyboard-2 | — | — | — | — |");
  const auto traj = md.find("| traj | 0.900 |");
  ASSERT_NE(raw, std::string::npos) << md;
  ASSERT_NE(sb2, std::string::npos) << md;
  ASSERT_NE(traj, std::string::npos) << md;
  EXPECT_LT(raw, sb2);
  EXPECT_LT(sb2, traj);
}

}  // namespace
}  // namespace motif::sweep
