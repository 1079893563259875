#include "data/synth.h"
#include "data/synth_motif1k.h"

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <numeric>
#include <random>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/hashing.h"
#include "common/log.h"
#include "common/output_policy.h"
#include "data/manifest.h"
#include "data/synth_motions.h"
#include "data/synth_render.h"
#include "data/video_frames.h"

namespace motif::data {
namespace fs = std::filesystem;
using synth::catalogue;

namespace {

uint64_t mix(uint64_t x) { return splitmix64(x); }

// Split per demo index: a seeded permutation puts the first test_n in test, next val_n in val.
std::vector<std::string> assign_splits(int n, uint64_t seed, const SynthOptions& o) {
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(perm.begin(), perm.end(), rng);
  const int test_n = static_cast<int>(std::ceil(o.test_fraction * n));
  const int val_n = static_cast<int>(std::ceil(o.val_fraction * n));
  std::vector<std::string> split(static_cast<size_t>(n), "train");
  for (int i = 0; i < n; ++i) {
    const int r = perm[static_cast<size_t>(i)];
    if (i < test_n) {
      split[static_cast<size_t>(r)] = "test";
    } else if (i < test_n + val_n) {
      split[static_cast<size_t>(r)] = "val";
    }
  }
  return split;
}

void write_mp4(const std::string& path, const std::vector<cv::Mat>& frames) {
  write_atomically(path, [&](const std::string& tmp) {
    const std::string tmp_mp4 = tmp + ".mp4";  // the FFMPEG backend picks the muxer by extension
    cv::VideoWriter w(tmp_mp4, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 10.0, frames[0].size());
    if (!w.isOpened()) throw DataError(fmt::format("{}: cannot open an mp4 writer", path));
    for (const auto& f : frames) {
      cv::Mat bgr;
      cv::cvtColor(f, bgr, cv::COLOR_RGB2BGR);
      w.write(bgr);
    }
    w.release();
    fs::rename(tmp_mp4, tmp);
  });
}

Demo make_demo(const SynthOptions& o, const std::string& agent, int index, const std::string& split,
               const std::string& dir) {
  std::mt19937_64 rng(mix(o.seed ^ mix(static_cast<uint64_t>(index) * 2 + (agent == "robot"))));
  const auto& cats = catalogue();
  const auto& cat = cats[static_cast<size_t>(index) % cats.size()];
  const auto& spec = cat.motions[std::uniform_int_distribution<size_t>(0, cat.motions.size() - 1)(rng)];
  const bool test = split == "test";
  synth::Scene scene;
  scene.size = o.frame_size;
  scene.agent = agent;
  scene.viewpoint = test ? synth::kTrainViewpoints +
                               std::uniform_int_distribution<int>(0, synth::kViewpoints - synth::kTrainViewpoints - 1)(rng)
                         : std::uniform_int_distribution<int>(0, synth::kTrainViewpoints - 1)(rng);
  scene.texture_seed = static_cast<uint32_t>(rng());
  const auto path = synth::make_motion_path(spec, rng);
  auto look = [&] {
    return test ? std::uniform_int_distribution<int>(synth::kTrainObjects, synth::kObjects - 1)(rng)
                : std::uniform_int_distribution<int>(0, synth::kTrainObjects - 1)(rng);
  };
  if (!cat.object.empty()) scene.objects.push_back({look(), path.object, path.object_radius});
  // One distractor in a corner away from the path's centre.
  const Point2 corner{path.object.x < 0.5f ? 0.88f : 0.12f, path.object.y < 0.5f ? 0.88f : 0.12f};
  scene.objects.push_back({look(), corner, 0.05f});

  const auto norm_traj = synth::sample_timing(path, o.frames, agent, rng);
  Demo d;
  d.id = fmt::format("{}-{:05d}", agent, index);
  d.agent = agent;
  d.category = cat.name;
  d.task = cat.task;
  d.motion = test ? spec.paraphrase : spec.motion;
  d.split = split;
  std::vector<cv::Mat> frames;
  const auto side = static_cast<float>(o.frame_size);
  for (const auto& p : norm_traj) {
    const Point2 v = synth::view_transform(scene.viewpoint, p);
    const Point2 poi{v.x * side, v.y * side};
    d.trajectory.push_back(poi);
    frames.push_back(synth::render_frame(scene, poi));
  }
  const fs::path demo_dir = fs::path(dir) / "demos" / d.id;
  if (o.video_format == "mp4") {
    fs::create_directories(demo_dir);
    d.video = (demo_dir / "video.mp4").string();
    write_mp4(d.video, frames);
  } else {
    fs::create_directories(demo_dir / "frames");
    d.video = (demo_dir / "frames").string();
    // The whole output folder is swapped in at the end, so frames need no per-file rename.
    for (size_t i = 0; i < frames.size(); ++i) {
      cv::Mat bgr;
      cv::cvtColor(frames[i], bgr, cv::COLOR_RGB2BGR);
      const std::string f = (demo_dir / "frames" / fmt::format("{:03d}.png", i)).string();
      if (!cv::imwrite(f, bgr, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
        throw DataError(fmt::format("{}: cannot write frame", f));
      }
    }
  }
  d.last_frame = (demo_dir / "last.png").string();
  write_rgb_image(d.last_frame, frames.back());
  return d;
}

}  // namespace

SynthSummary synthesize(const SynthOptions& o) {
  if (o.out.empty()) throw ConfigError("synth: --out is required");
  if (o.human < 0 || o.robot < 0 || o.human + o.robot == 0) {
    throw ConfigError(fmt::format("synth: --human {} and --robot {} must be >= 0 and not both 0",
                                  o.human, o.robot));
  }
  if (o.frame_size < 32 || o.frames < 2) {
    throw ConfigError(fmt::format("synth: frame size {} (>= 32) or frames {} (>= 2) too small",
                                  o.frame_size, o.frames));
  }
  if (o.layout != "manifest" && o.layout != "motif1k") {
    throw ConfigError(fmt::format("synth: --layout: expected manifest|motif1k, got {}", o.layout));
  }
  if (o.video_format != "frames" && o.video_format != "mp4") {
    throw ConfigError(fmt::format("synth: --video-format: expected frames|mp4, got {}", o.video_format));
  }
  const fs::path out = fs::absolute(o.out).lexically_normal();
  const OutputTarget target{out.string(), OutputKind::kSynthData, {}, o.force};
  check_output_folder(target);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_report = t0;
  SynthSummary s;
  std::vector<Demo> demos;
  write_output_folder(target, [&](const std::string& tmp) {
    for (const std::string agent : {"human", "robot"}) {
      const int n = agent == "human" ? o.human : o.robot;
      const auto splits = assign_splits(n, mix(o.seed + (agent == "robot" ? 7 : 3)), o);
      for (int i = 0; i < n; ++i) {
        demos.push_back(make_demo(o, agent, i, splits[static_cast<size_t>(i)], tmp));
        const auto now = std::chrono::steady_clock::now();
        if (now - last_report > std::chrono::seconds(2)) {
          const double sec = std::chrono::duration<double>(now - t0).count();
          log_info("synth: {}/{} demos ({:.1f} demos/s)", demos.size(), o.human + o.robot,
                   static_cast<double>(demos.size()) / sec);
          last_report = now;
        }
      }
    }
    if (o.layout == "motif1k") {
      write_motif1k_layout(tmp, demos);
      fs::remove_all(fs::path(tmp) / "demos");
    } else {
      // Paths in the manifest are relative to the output folder, so rebase them after the swap.
      std::vector<Demo> rebased = demos;
      for (auto& d : rebased) {
        d.video = (out / fs::path(d.video).lexically_relative(tmp)).string();
        d.last_frame = (out / fs::path(d.last_frame).lexically_relative(tmp)).string();
      }
      write_manifest((fs::path(tmp) / "manifest.json").string(), out.string(), rebased);
    }
    for (const auto& d : demos) {
      s.train += d.split == "train";
      s.val += d.split == "val";
      s.test += d.split == "test";
    }
    s.demos = static_cast<int>(demos.size());
    nlohmann::json info = {{"created_by", "motif synth"}, {"catalogue_version", 1},
                           {"seed", o.seed}, {"human", o.human}, {"robot", o.robot},
                           {"frame_size", o.frame_size}, {"frames", o.frames},
                           {"video_format", o.video_format}, {"layout", o.layout},
                           {"splits", {{"train", s.train}, {"val", s.val}, {"test", s.test}}}};
    write_text_atomically((fs::path(tmp) / "synth.json").string(), info.dump(2) + "\n");
  });
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("synth: {} demos (train {}, val {}, test {}) in {:.1f} s ({:.1f} demos/s) -> {}", s.demos,
           s.train, s.val, s.test, s.seconds, s.demos / std::max(s.seconds, 1e-9), out.string());
  return s;
}

}  // namespace motif::data
