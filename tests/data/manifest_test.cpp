// Manifests (ours and MotIF-1K's), their errors, and the command line end to end.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "data/manifest.h"
#include "data/representation.h"
#include "data/shard_format.h"
#include "data/synth_motions.h"
#include "tests/support/test_support.h"

namespace motif::data {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  write_text_atomically(p, text);
  return p;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kDemo =
    R"({"id": "h1", "agent": "human", "category": "shake", "task": "shake the bottle",
        "motion": "shake up and down", "split": "train", "video": "v/h1", "last_frame": "v/h1.png",
        "num_steps": 2, "trajectory": [[1, 2], [3.5, 4]]})";

TEST(Manifest, LoadsJsonListAndJsonl) {
  const std::string dir = test::temp_dir("manifest");
  const auto a = load_manifest(write(dir, "a.json", std::string("[") + kDemo + "]"), dir);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].id, "h1");
  EXPECT_EQ(a[0].video, dir + "/v/h1");
  ASSERT_EQ(a[0].trajectory.size(), 2u);
  EXPECT_FLOAT_EQ(a[0].trajectory[1].x, 3.5f);
  std::string one_line = kDemo;
  std::replace(one_line.begin(), one_line.end(), '\n', ' ');
  const auto b = load_manifest(write(dir, "b.jsonl", one_line + "\n\n" + one_line + "\n"), dir);
  EXPECT_EQ(b.size(), 2u);
  EXPECT_THAT(error_of([&] { check_unique_ids(b); }), HasSubstr("duplicate demo id 'h1'"));
}

TEST(Manifest, ErrorsNameFileEntryAndKey) {
  const std::string dir = test::temp_dir("manifest");
  auto load = [&](const std::string& text) {
    return error_of([&] { load_manifest(write(dir, "m.json", text), dir); });
  };
  EXPECT_THAT(load("[{\"id\": 1,"), HasSubstr("m.json: invalid JSON"));
  nlohmann::json d = nlohmann::json::parse(kDemo);
  d.erase("motion");
  EXPECT_THAT(load("[" + d.dump() + "]"), HasSubstr("entry 0 (id h1): missing required key 'motion'"));
  d = nlohmann::json::parse(kDemo);
  d["agent"] = "dog";
  EXPECT_THAT(load("[" + d.dump() + "]"), HasSubstr("expected \"human\" or \"robot\", got \"dog\""));
  d = nlohmann::json::parse(kDemo);
  d["video"] = "../../etc/passwd";
  EXPECT_THAT(load("[" + d.dump() + "]"), HasSubstr("escapes the root folder"));
  d = nlohmann::json::parse(kDemo);
  d["trajectory"] = {{1, 2}, {"x"}};
  EXPECT_THAT(load("[" + d.dump() + "]"), HasSubstr("trajectory[1]: expected [x, y]"));
  EXPECT_THAT(error_of([&] { resolve_under_root(dir, "/etc/passwd", "here"); }),
              HasSubstr("here: path '/etc/passwd' escapes"));
  EXPECT_EQ(resolve_under_root(dir, "a/../b.png", "x"), dir + "/b.png");
}

// Containment is checked on the resolved path: a symbolic link inside the root that leads out of it
// is refused unless --follow-symlinks; one that stays inside is fine.
TEST(Manifest, SymlinksOutOfTheRootNeedFollowSymlinks) {
  const std::string dir = test::temp_dir("manifest");
  const std::string root = dir + "/root";
  fs::create_directories(root + "/v");
  write(dir, "secret.png", "outside");
  write(root, "v/inside.png", "inside");
  fs::create_symlink(dir + "/secret.png", root + "/v/h1.png");
  fs::create_symlink(root + "/v/inside.png", root + "/v/alias.png");
  fs::create_directory_symlink(dir, root + "/up");
  EXPECT_EQ(resolve_under_root(root, "v/alias.png", "x"), root + "/v/alias.png");
  EXPECT_THAT(error_of([&] { resolve_under_root(root, "v/h1.png", "m.json: entry 0: last_frame"); }),
              HasSubstr("m.json: entry 0: last_frame: path 'v/h1.png' leads outside the root folder"));
  EXPECT_THAT(error_of([&] { resolve_under_root(root, "up/secret.png", "x"); }), HasSubstr("--follow-symlinks"));
  EXPECT_THAT(error_of([&] { load_manifest(write(root, "m.json", std::string("[") + kDemo + "]"), root); }),
              HasSubstr("through a symbolic link"));
  set_follow_symlinks(true);
  EXPECT_EQ(resolve_under_root(root, "v/h1.png", "x"), root + "/v/h1.png");
  set_follow_symlinks(false);
}

TEST(Manifest, ReadsMotif1kFilesAsTheyAre) {
  const std::string dir = test::temp_dir("motif1k");
  const std::string text = R"([{"traj_idx": 0, "num_steps": 38, "trajectory": [[210, 123], [211, 122]],
      "last_frame_path": "../data/MotIF/stretch_motion/last_frame_trajviz/traj0.jpg",
      "video_path": "../data/MotIF/stretch_motion/videos_trajviz/traj0.mp4",
      "task_instruction": "shake the boba",
      "motion_description": "move to the right and to the left, repeating this sequence 3 times"},
     {"traj_idx": 1, "num_steps": 2, "trajectory": [[1, 1], [2, 2]], "last_frame_path": "x.jpg",
      "video_path": "", "task_instruction": "do something", "motion_description": "m"}])";
  const auto demos = load_any_manifest(write(dir, "stretch_motion_data_info.json", text), dir, {});
  ASSERT_EQ(demos.size(), 2u);
  EXPECT_EQ(demos[0].id, "robot-traj0");
  EXPECT_EQ(demos[0].agent, "robot");
  EXPECT_EQ(demos[0].category, "shake");
  EXPECT_EQ(demos[0].split, "train");
  EXPECT_EQ(demos[0].last_frame, dir + "/stretch_motion/last_frame_raw/traj0.jpg");
  EXPECT_EQ(demos[0].video, dir + "/stretch_motion/videos_raw/traj0.mp4");
  EXPECT_EQ(demos[1].category, "unknown");
  ManifestDefaults d;
  d.category = "wipe";
  d.split = "test";
  const auto again = load_any_manifest(dir + "/stretch_motion_data_info.json", dir, d);
  EXPECT_EQ(again[1].category, "wipe");
  EXPECT_EQ(again[1].split, "test");
  EXPECT_THAT(error_of([&] { load_any_manifest(write(dir, "odd.json", text), dir, {}); }),
              HasSubstr("cannot infer the agent"));
  EXPECT_EQ(category_from_instruction("brush the doll's hair"), "brush_hair");
  EXPECT_EQ(category_from_instruction("open the cabinet"), "open_close_cabinet");
  // Every task of the synthetic catalogue (motif synth, also in its MotIF-1K layout) maps to its own
  // category, so ingesting the imitation release infers what synth meant.
  for (const auto& c : synth::catalogue()) EXPECT_EQ(category_from_instruction(c.task), c.name) << c.task;
}

TEST(Manifest, MissingFilesGiveDefinedErrors) {
  const std::string dir = test::temp_dir("missing");
  Demo d;
  d.id = "x1";
  d.source = "m.json: entry 0";
  d.last_frame = dir + "/nope.png";
  d.video = dir + "/nope.mp4";
  d.trajectory = {{1, 1}};
  EXPECT_THAT(error_of([&] { render_representation(d, Representation::parse("traj"), {}); }),
              HasSubstr("demo x1 (m.json: entry 0): neither the last frame"));
  EXPECT_THAT(error_of([&] { render_representation(d, Representation::parse("storyboard-4"), {}); }),
              HasSubstr("video '" + dir + "/nope.mp4' missing"));
  EXPECT_THAT(error_of([] { Representation::parse("storyboard-3"); }),
              HasSubstr("expected traj|raw|flow|storyboard-2"));
}

// --- the command line, end to end -------------------------------------------------------------

std::string run_ok(const std::string& args) {
  std::string out;
  const int rc = test::run_command(test::motif_binary() + " " + args, &out);
  EXPECT_EQ(rc, 0) << args << "\n" << out;
  return out;
}

TEST(Cli, SynthBuildShardsInspect) {
  const std::string dir = test::temp_dir("cli");
  run_ok(fmt::format("synth --out {0}/a --human 14 --robot 13 --seed 7 --frames 10", dir));
  run_ok(fmt::format("synth --out {0}/b --human 14 --robot 13 --seed 7 --frames 10", dir));
  EXPECT_EQ(read_text_file(dir + "/a/manifest.json"), read_text_file(dir + "/b/manifest.json"));
  const auto demos = load_manifest(dir + "/a/manifest.json", dir + "/a");
  ASSERT_EQ(demos.size(), 27u);
  std::set<std::string> splits, agents;
  for (const auto& d : demos) {
    splits.insert(d.split);
    agents.insert(d.agent);
    EXPECT_EQ(d.trajectory.size(), 10u);
    EXPECT_TRUE(fs::exists(d.last_frame)) << d.last_frame;
  }
  EXPECT_EQ(splits, (std::set<std::string>{"test", "train", "val"}));
  EXPECT_EQ(agents, (std::set<std::string>{"human", "robot"}));
  for (const std::string rep : {"traj", "storyboard-4", "flow", "raw"}) {
    run_ok(fmt::format("build-shards --manifest {0}/a/manifest.json --root {0}/a --out {0}/s-{1} "
                       "--representation {1} --negatives 4 --image-size 48 --negative-pool all", dir, rep));
  }
  const auto j = nlohmann::json::parse(run_ok(fmt::format("shards inspect {}/s-traj --json 2>/dev/null", dir)));
  EXPECT_EQ(j["schema_version"], kShardSchemaVersion);
  EXPECT_EQ(j["shards_per_feature_cache"]["none"], j["shards"]);
  EXPECT_EQ(j["representation"], "traj");
  EXPECT_EQ(j["image_size"], 48);
  EXPECT_EQ(j["images"], 27);
  EXPECT_EQ(j["pairs_per_label"]["positive"], 27);
  EXPECT_EQ(j["pairs_per_label"]["negative"], 27 * 4);
  EXPECT_EQ(j["pairs_per_agent"]["robot"], 13 * 5);
  EXPECT_THAT(run_ok(fmt::format("shards inspect {}/s-flow", dir)), HasSubstr("representation flow"));
  // Per-split pools (the default) can be too small for 4 negatives: fewer, with a warning.
  EXPECT_THAT(run_ok(fmt::format("build-shards --manifest {0}/a/manifest.json --root {0}/a --out {0}/s-split "
                                 "--negatives 4 --image-size 48", dir)),
              HasSubstr("got fewer than 4 negatives"));
  // Rebuilding into the same folder replaces it; a foreign folder, or a user's file put into a
  // shard folder, is refused (common/output_policy.h) unless --force says so.
  const auto rebuild = fmt::format("build-shards --manifest {0}/a/manifest.json --root {0}/a --out {0}/s-traj "
                                   "--representation traj --negatives 4 --image-size 48", dir);
  run_ok(rebuild);
  fs::create_directories(dir + "/foreign");
  write(dir + "/foreign", "keep.txt", "mine");
  std::string out;
  EXPECT_EQ(test::run_command(fmt::format("{1} build-shards --manifest {0}/a/manifest.json --root {0}/a "
                                          "--out {0}/foreign", dir, test::motif_binary()), &out), 2);
  EXPECT_THAT(out, HasSubstr("was not written by motif as a shards folder"));
  EXPECT_THAT(out, HasSubstr("--force"));
  EXPECT_TRUE(fs::exists(dir + "/foreign/keep.txt"));
  write(dir + "/s-traj", "notes.txt", "mine");
  EXPECT_EQ(test::run_command(fmt::format("{} {}", test::motif_binary(), rebuild), &out), 2);
  EXPECT_THAT(out, HasSubstr("notes.txt"));
  EXPECT_TRUE(fs::exists(dir + "/s-traj/notes.txt"));
  run_ok(rebuild + " --force");
  EXPECT_FALSE(fs::exists(dir + "/s-traj/notes.txt"));
  // The dataset root (an input) is never replaced, --force or not.
  EXPECT_EQ(test::run_command(fmt::format("{1} build-shards --manifest {0}/a/manifest.json --root {0}/a --out {0}/a "
                                          "--force", dir, test::motif_binary()), &out), 2);
  EXPECT_THAT(out, HasSubstr("input"));
  EXPECT_TRUE(fs::exists(dir + "/a/manifest.json"));
  // The negative pool is one of its spellings, named in the error otherwise.
  EXPECT_EQ(test::run_command(fmt::format("{1} build-shards --manifest {0}/a/manifest.json --root {0}/a "
                                          "--out {0}/s-bad --negative-pool every", dir, test::motif_binary()), &out), 2);
  EXPECT_THAT(out, HasSubstr("--negative-pool: expected split or all, got \"every\""));
  EXPECT_FALSE(fs::exists(dir + "/s-bad"));
  EXPECT_EQ(nlohmann::json::parse(read_text_file(dir + "/s-flow/index.json"))["negative_pool"], "all");
  EXPECT_EQ(nlohmann::json::parse(read_text_file(dir + "/s-split/index.json"))["negative_pool"], "split");
}

TEST(Cli, BadManifestFailsWithTheFileName) {
  const std::string dir = test::temp_dir("cli");
  write(dir, "bad.json", "[{\"id\": \"x\"}]");
  std::string out;
  const int rc = test::run_command(fmt::format("{0} build-shards --manifest {1}/bad.json --root {1} "
                                               "--out {1}/s --representation traj", test::motif_binary(), dir), &out);
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("bad.json: entry 0 (id x): missing required key 'agent'"));
  EXPECT_FALSE(fs::exists(dir + "/s"));
}

TEST(Cli, MissingVideosAreSkippedWithAWarningOrFailUnderStrict) {
  const std::string dir = test::temp_dir("cli");
  run_ok(fmt::format("synth --out {0}/a --human 4 --robot 0 --seed 1 --frames 6", dir));
  fs::remove_all(dir + "/a/demos/human-00001/frames");
  std::string out = run_ok(fmt::format("build-shards --manifest {0}/a/manifest.json --root {0}/a --out {0}/s "
                                       "--representation storyboard-2 --negatives 2 --image-size 32", dir));
  EXPECT_THAT(out, HasSubstr("demo human-00001: skipped"));
  const auto idx = nlohmann::json::parse(read_text_file(dir + "/s/index.json"));
  EXPECT_EQ(idx["skipped"].size(), 1u);
  EXPECT_EQ(test::run_command(fmt::format("{1} build-shards --manifest {0}/a/manifest.json --root {0}/a "
                                          "--out {0}/s2 --representation flow --strict", dir, test::motif_binary()),
                              &out), 1);
  EXPECT_THAT(out, HasSubstr("human-00001"));
}

}  // namespace
}  // namespace motif::data
