// `motif score` and `motif rank` end to end through the binary: the hf-tiny model with the fixture's
// PEFT adapter (--model/--adapter) on demos written by `motif synth`, and a tiny run trained for a
// few steps (--run, whose shards decide the default representation). The P(1) the binary prints
// is compared with score_batch run in this process on the same image.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "data/demo_folder.h"
#include "data/representation.h"
#include "eval/detector.h"
#include "processor/image_preprocess.h"
#include "tests/support/synth_detector.h"
#include "tests/support/test_support.h"
#include "train/session.h"

namespace motif::train {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

const char* kTask = "shake the bottle";
const char* kMotion = "move up and down 3 times";
// bf16 frozen weights against f32 on hf-tiny: logit differences near 1 moved by up to 0.025 (3 steps
// of bf16 at that size, 2^-7 each) when measured; twice that is allowed.
constexpr double kBf16LogitTolerance = 0.05;
// The bf16 LoRA branch against the fp32 one, both on bf16 frozen weights, hf-tiny with its PEFT
// adapter: logit differences near 1 moved by up to 0.0072 over 6 synthetic demos × 3 motions when
// measured; twice that is allowed.
constexpr double kBf16BranchLogitTolerance = 0.015;

struct Result {
  int code = 0;
  std::string out, err;
};

// Runs `motif --threads 1 ARGS` with stdout and stderr kept apart.
Result motif(const std::string& args, const std::string& dir) {
  const auto out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  Result r;
  r.code = test::run_command(fmt::format("{{ {} --threads 1 {} > {} 2> {}; }}", test::motif_binary(), args, out, err));
  r.out = test::read_file(out);
  r.err = test::read_file(err);
  return r;
}

// Everything the tests share, made once per test process: 6 synthetic demos and a PEFT adapter
// folder from the fixture.
struct World : test::SynthDetector {
  World() : SynthDetector("detector_cli", "--human 3 --robot 3 --seed 3") {}
  static World& get() {
    static World w;
    return w;
  }
  // The same detector in this process (what open_detector builds for --model/--adapter).
  Session session() const {
    TrainConfig c;
    c.source_file = "<test>";
    c.model.weights = test::fixture("hf-tiny/model.safetensors");
    c.model.config = test::fixture("hf-tiny/config.json");
    c.tokenizer = test::fixture("hf-tiny/tokenizer/tokenizer.model");
    c.data.shards = "-";
    c.lora.enabled = false;
    c.validate();
    auto s = open_session(c, adapter);
    s.model->eval();
    s.adapter->set_training(false);
    return s;
  }
};

struct DetectorCli : ::testing::Test {
  World& w = World::get();
  std::string dir = test::temp_dir("detector_cli_case");
  Result run(const std::string& args) { return motif(args, dir); }
  std::string score_demo(const std::string& demo, const std::string& extra) {
    return fmt::format("score {} --demo {} --task \"{}\" {}", w.detector_args(), demo, kTask, extra);
  }
};

nlohmann::json parse_json(const Result& r) {
  EXPECT_EQ(r.code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST_F(DetectorCli, ScorePrintsOneRowPerMotionAndJsonMatchesScoreBatch) {
  const std::vector<std::string> motions = {kMotion, "move to the left", "make a circle clockwise"};
  std::string motion_args;
  for (const auto& m : motions) motion_args += fmt::format(" --motion \"{}\"", m);
  const auto table = run(score_demo(w.demos[0], motion_args));
  ASSERT_EQ(table.code, 0) << table.err;
  // A Markdown table: header, separator, one row per motion.
  std::vector<std::string> rows;
  std::istringstream lines(table.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) == 0 && line.find("| motion |") == std::string::npos) rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), motions.size()) << table.out;
  for (size_t i = 0; i < motions.size(); ++i) EXPECT_THAT(rows[i], HasSubstr(motions[i]));

  const auto j = parse_json(run(score_demo(w.demos[0], motion_args + " --json")));
  ASSERT_EQ(j.at("results").size(), motions.size());
  EXPECT_EQ(j.at("representation"), "traj");  // no run: the default
  EXPECT_EQ(j.at("image_size"), 28);          // the model's image size

  // The same image scored in this process.
  auto session = w.session();
  data::DemoFolderLoader loader;
  data::RenderOptions ro;
  ro.image_size = 28;
  const cv::Mat img = data::render_representation(loader.load(w.demos[0]), data::Representation::parse("traj"), ro);
  for (size_t i = 0; i < motions.size(); ++i) {
    const auto& r = j.at("results")[i];
    EXPECT_EQ(r.at("motion"), motions[i]);
    const double p1 = r.at("p1").get<double>(), diff = r.at("logit_diff").get<double>();
    EXPECT_GE(p1, 0.0);
    EXPECT_LE(p1, 1.0);
    EXPECT_NEAR(p1, 1.0 / (1.0 + std::exp(-diff)), 1e-12);
    EXPECT_EQ(r.at("decision").get<int>(), p1 > 0.5 ? 1 : 0);
    Example ex;
    ex.image = img;
    ex.task = kTask;
    ex.motion = motions[i];
    const auto direct = eval::score_batch(session.model, *session.builder, session.builder->build({ex}));
    EXPECT_NEAR(p1, direct[0].p1, 1e-6) << motions[i];
    EXPECT_NEAR(diff, direct[0].logit_diff, 1e-5) << motions[i];
  }
  // The motions get different scores (the text reaches the model).
  EXPECT_NE(j["results"][0]["p1"], j["results"][1]["p1"]);

  // --threshold 0 decides 1 everywhere.
  const auto t = parse_json(run(score_demo(w.demos[0], motion_args + " --json --threshold 0")));
  for (const auto& r : t.at("results")) EXPECT_EQ(r.at("decision"), 1);
  EXPECT_EQ(t.at("threshold"), 0.0);

  // --dtype bf16 keeps the frozen weights in bf16 (how a 7B model fits): the same scores within
  // bf16's rounding, not the f32 bits; another dtype is refused by name.
  const auto b = parse_json(run(score_demo(w.demos[0], motion_args + " --json --dtype bf16")));
  bool any_different = false;
  for (size_t i = 0; i < motions.size(); ++i) {
    const double f32 = j["results"][i]["logit_diff"].get<double>(), bf16 = b["results"][i]["logit_diff"].get<double>();
    EXPECT_NEAR(bf16, f32, kBf16LogitTolerance) << motions[i];
    any_different |= bf16 != f32;
  }
  EXPECT_TRUE(any_different) << "--dtype bf16 did not reach the model";
  const auto bad = run(score_demo(w.demos[0], motion_args + " --dtype f16"));
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.err, HasSubstr("--dtype"));
}

// --lora-dtype bf16 (opt-in, for speed at 7B): on bf16 frozen weights the LoRA branch runs on the
// bf16 GEMM too — scores move by the branch's rounding only, not the bits of the fp32 branch.
// Refused where it means nothing: fp32 weights carry the adapter merged (exact).
TEST_F(DetectorCli, Bf16LoraBranchMovesScoresByItsRoundingOnly) {
  const auto motions = fmt::format(" --motion \"{}\" --motion \"move to the left\" --json --dtype bf16", kMotion);
  const auto f32_branch = parse_json(run(score_demo(w.demos[0], motions)));
  const auto bf16_branch = parse_json(run(score_demo(w.demos[0], motions + " --lora-dtype bf16")));
  ASSERT_EQ(bf16_branch.at("results").size(), 2u);
  bool any_different = false;
  for (size_t i = 0; i < 2; ++i) {
    const double f32 = f32_branch["results"][i]["logit_diff"].get<double>();
    const double bf16 = bf16_branch["results"][i]["logit_diff"].get<double>();
    EXPECT_NEAR(bf16, f32, kBf16BranchLogitTolerance) << i;
    any_different |= bf16 != f32;
  }
  EXPECT_TRUE(any_different) << "--lora-dtype bf16 did not reach the branch";
  const auto merged = run(score_demo(w.demos[0], fmt::format("--motion \"{}\" --lora-dtype bf16", kMotion)));
  EXPECT_NE(merged.code, 0);
  EXPECT_THAT(merged.err, HasSubstr("--lora-dtype bf16"));
  EXPECT_THAT(merged.err, HasSubstr("merged"));
  const auto bad = run(score_demo(w.demos[0], fmt::format("--motion \"{}\" --dtype bf16 --lora-dtype f16", kMotion)));
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.err, HasSubstr("--lora-dtype"));
}

TEST_F(DetectorCli, ImageOfTheRenderedDemoScoresLikeTheDemo) {
  const auto id = fs::path(w.demos[1]).filename().string();
  const auto png = dir + "/rendered.png";
  // `motif render` reaches the demo through the manifest, an independent path to the same pixels.
  const auto rendered = run(fmt::format("render --manifest {}/manifest.json --root {} --demo {} --representation traj "
                                        "--image-size 28 --out {}",
                                        w.synth, w.synth, id, png));
  ASSERT_EQ(rendered.code, 0) << rendered.err;
  const auto motion = fmt::format("--motion \"{}\" --json", kMotion);
  const auto from_demo = parse_json(run(score_demo(w.demos[1], motion)));
  const auto from_image = parse_json(
      run(fmt::format("score {} --image {} --task \"{}\" {}", w.detector_args(), png, kTask, motion)));
  EXPECT_EQ(from_image.at("input_kind"), "image");
  EXPECT_EQ(from_image["results"][0]["p1"].get<double>(), from_demo["results"][0]["p1"].get<double>());
  EXPECT_EQ(from_image["results"][0]["logit_diff"].get<double>(), from_demo["results"][0]["logit_diff"].get<double>());

  // A stand-alone copy of the folder with trajectory.json instead of the manifest entry: same score.
  const auto copy = dir + "/standalone";
  fs::copy(w.demos[1], copy, fs::copy_options::recursive);
  const auto manifest = nlohmann::json::parse(test::read_file(w.synth + "/manifest.json"));
  for (const auto& e : manifest) {
    if (e.at("id") == id) std::ofstream(copy + "/trajectory.json") << e.at("trajectory").dump();
  }
  const auto from_copy = parse_json(run(score_demo(copy, motion)));
  EXPECT_EQ(from_copy["results"][0]["p1"].get<double>(), from_demo["results"][0]["p1"].get<double>());
}

TEST_F(DetectorCli, RankOrdersByP1AndLogitDifference) {
  // Demo folders plus one image file (the rendered first demo) in one folder.
  const auto pool = dir + "/pool";
  fs::create_directories(pool);
  for (const auto& d : w.demos) fs::create_directory_symlink(d, pool + "/" + fs::path(d).filename().string());
  const auto first = fs::path(w.demos[0]).filename().string();
  ASSERT_EQ(run(fmt::format("render --manifest {}/manifest.json --root {} --demo {} --image-size 28 --out {}/aa.png",
                            w.synth, w.synth, first, pool))
                .code,
            0);
  std::ofstream(pool + "/notes.txt") << "not a demo\n";
  const auto csv = dir + "/rank.csv";
  const auto r = run(fmt::format("rank {} --task \"{}\" --motion \"{}\" --demos {} --batch-size 4 --out {}",
                                 w.detector_args(), kTask, kMotion, pool, csv));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("demos scored"));  // progress
  EXPECT_THAT(r.out, HasSubstr("| rank | demo | P(1) | logit diff | rank by logit diff |"));

  std::istringstream lines(test::read_file(csv));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "rank,demo,p1,logit_diff,rank_logit_diff,kind,path");
  struct Row {
    int64_t rank, rank_logit;
    std::string demo;
    double p1, diff;
  };
  std::vector<Row> rows;
  while (std::getline(lines, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 7u) << line;
    rows.push_back({std::stoll(f[0]), std::stoll(f[4]), f[1], std::stod(f[2]), std::stod(f[3])});
  }
  ASSERT_EQ(rows.size(), w.demos.size() + 1);  // notes.txt ignored
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GE(rows[i - 1].p1, rows[i].p1) << "row " << i;
    EXPECT_GE(rows[i - 1].diff, rows[i].diff) << "row " << i;
    EXPECT_LE(rows[i - 1].rank, rows[i].rank);
  }
  EXPECT_EQ(rows[0].rank, 1);
  EXPECT_EQ(rows[0].rank_logit, 1);
  for (const auto& row : rows) {
    EXPECT_GE(row.p1, 0.0);
    EXPECT_LE(row.p1, 1.0);
  }
  // The image of the first demo and the demo itself get the same score.
  const auto img_row = std::find_if(rows.begin(), rows.end(), [](const Row& x) { return x.demo == "aa.png"; });
  const auto demo_row = std::find_if(rows.begin(), rows.end(), [&](const Row& x) { return x.demo == first; });
  ASSERT_NE(img_row, rows.end());
  ASSERT_NE(demo_row, rows.end());
  EXPECT_NEAR(img_row->p1, demo_row->p1, 1e-6);  // in different batches: not bit-identical
  // Each rank's P(1) equals what `motif score` prints for that demo.
  const std::string top_path = rows[0].demo == "aa.png" ? w.demos[0] : pool + "/" + rows[0].demo;
  const auto top = parse_json(run(score_demo(top_path, fmt::format("--motion \"{}\" --json", kMotion))));
  EXPECT_NEAR(top["results"][0]["p1"].get<double>(), rows[0].p1, 1e-6);

  // --top 2 and Markdown output.
  const auto md = dir + "/rank.md";
  ASSERT_EQ(run(fmt::format("rank {} --task \"{}\" --motion \"{}\" --demos {} --top 2 --out {}", w.detector_args(), kTask,
                            kMotion, pool, md))
                .code,
            0);
  const auto text = test::read_file(md);
  EXPECT_THAT(text, HasSubstr("| rank | demo |"));
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3 + 1 + 2 + 2) << text;  // heading, blank, header + sep, 2 rows
}

// A demo folder with only the last frame: no trajectory (and no manifest around), no video.
std::string bare_demo(const World& w, const std::string& dir) {
  const auto bare = dir + "/bare";
  fs::create_directories(bare);
  fs::copy_file(w.demos[0] + "/last.png", bare + "/last.png");
  return bare;
}

TEST_F(DetectorCli, ScoreRejectsBadInputs) {
  const auto args = w.detector_args();
  // Missing image.
  auto r = run(fmt::format("score {} --image {}/nope.png --task t --motion m", args, dir));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("nope.png"));
  EXPECT_THAT(r.err, HasSubstr("does not exist"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("loaded adapter")));  // checked before the weights load
  // Undecodable image.
  std::ofstream(dir + "/corrupt.png") << "\x89PNG\r\n\x1a\n this is not a png";
  r = run(fmt::format("score {} --image {}/corrupt.png --task t --motion m", args, dir));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("corrupt.png"));
  EXPECT_THAT(r.err, HasSubstr("could not be decoded"));
  // No --motion.
  r = run(fmt::format("score {} --demo {} --task t", args, w.demos[0]));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.out + r.err, HasSubstr("--motion"));
  // Neither --image nor --demo.
  r = run(fmt::format("score {} --task t --motion m", args));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("--image FILE or --demo FOLDER"));
  // A demo folder without a trajectory: traj names the folder and the missing item; raw works.
  const auto bare = bare_demo(w, dir);
  r = run(fmt::format("score {} --demo {} --task t --motion m", args, bare));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr(bare));
  EXPECT_THAT(r.err, HasSubstr("needs a trajectory"));
  r = run(fmt::format("score {} --demo {} --task t --motion m --representation raw", args, bare));
  EXPECT_EQ(r.code, 0) << r.err;
  // storyboard needs the video.
  r = run(fmt::format("score {} --demo {} --task t --motion m --representation storyboard-4", args, bare));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("needs a video"));
  // Not a demo folder at all.
  fs::create_directories(dir + "/empty");
  r = run(fmt::format("score {} --demo {}/empty --task t --motion m", args, dir));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("is not a demo folder"));
}

TEST_F(DetectorCli, RankRejectsBadInputsAndSkipsUnrenderableDemos) {
  const auto args = w.detector_args();
  // Empty --demos folder.
  fs::create_directories(dir + "/empty");
  auto r = run(fmt::format("rank {} --task t --motion m --demos {}/empty", args, dir));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("no demo folders"));
  EXPECT_THAT(r.err, HasSubstr(dir + "/empty"));
  // rank skips an unrenderable demo (and --strict makes it an error).
  const auto pool = dir + "/pool";
  fs::create_directories(pool);
  fs::create_directory_symlink(w.demos[0], pool + "/good");
  fs::create_directory_symlink(bare_demo(w, dir), pool + "/bare");
  r = run(fmt::format("rank {} --task t --motion m --demos {}", args, pool));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("skipping bare"));
  EXPECT_THAT(r.out, HasSubstr("(1 skipped)"));
  r = run(fmt::format("rank {} --task t --motion m --demos {} --strict", args, pool));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("needs a trajectory"));
  // Wrong --out extension: a usage error (exit 2) before anything is loaded.
  r = run(fmt::format("rank {} --task t --motion m --demos {} --out {}/x.txt", args, pool, dir));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(".csv or .md"));
}

// A tiny run trained for a few steps on raw-representation shards: score --run takes the run's
// representation and image size, and agrees with --model/--adapter on the run's adapter.
TEST_F(DetectorCli, RunFolderUsesItsShardsRepresentation) {
  const auto shards = dir + "/shards", run_dir = dir + "/run";
  auto r = run(fmt::format("build-shards --manifest {}/manifest.json --root {} --out {} --representation raw "
                           "--negatives 3 --image-size 28",
                           w.synth, w.synth, shards));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(fmt::format("train --config {}/configs/tiny.yaml --set tokenizer={} --set data.shards={} --set train.threads=1 "
                      "--set train.max_steps=3 --set train.batch_size=4 --set checkpoint.every_steps=0 "
                      "--set eval.max_items=4 --out {}",
                      test::repo_root(), test::fixture("hf-tiny/tokenizer/tokenizer.model"), shards, run_dir));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto motion = fmt::format("--task \"{}\" --motion \"{}\" --json", kTask, kMotion);
  const auto by_run = parse_json(run(fmt::format("score --run {} --demo {} {}", run_dir, w.demos[2], motion)));
  EXPECT_EQ(by_run.at("representation"), "raw");
  EXPECT_EQ(by_run.at("image_size"), 28);
  const double p1 = by_run["results"][0]["p1"].get<double>();
  EXPECT_GE(p1, 0.0);
  EXPECT_LE(p1, 1.0);
  // Explicit --representation overrides the run's.
  const auto traj = parse_json(
      run(fmt::format("score --run {} --demo {} {} --representation traj", run_dir, w.demos[2], motion)));
  EXPECT_EQ(traj.at("representation"), "traj");
  EXPECT_NE(traj["results"][0]["p1"].get<double>(), p1);  // a different image
  // rank --run works on the same folder of demos.
  r = run(fmt::format("rank --run {} --task \"{}\" --motion \"{}\" --demos {}/demos", run_dir, kTask, kMotion, w.synth));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("representation raw from the run's shards"));

  // eval --run on shards of another representation or size is refused before the model loads.
  const auto other = dir + "/shards-traj";
  r = run(fmt::format("build-shards --manifest {}/manifest.json --root {} --out {} --representation traj "
                      "--negatives 3 --image-size 56", w.synth, w.synth, other));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run(fmt::format("eval --run {} --shards {} --split val --out {}/eval-other", run_dir, other, dir));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("representation: trained on raw"));
  EXPECT_THAT(r.err, HasSubstr("image size: trained on 28 px"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("loaded adapter")));
  r = run(fmt::format("eval --run {} --shards {} --split nope --out {}/eval-other", run_dir, shards, dir));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no items with split 'nope' (splits present: "));
  r = run(fmt::format("eval --run {} --shards {} --split val --max-items 4 --allow-mismatch --out {}/eval-other", run_dir,
                      other, dir));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--allow-mismatch: representation"));

  // The run trained its projector: without the projector file it is refused, not scored with the base one.
  std::filesystem::remove(run_dir + "/adapter/non_lora_trainables.safetensors");
  r = run(fmt::format("score --run {} --demo {} {}", run_dir, w.demos[2], motion));
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("the trained projector is missing"));
}

}  // namespace
}  // namespace motif::train
