#include "data/representation.h"

#include <filesystem>

#include "common/error.h"
#include "common/log.h"
#include "data/square_image.h"
#include "data/storyboard.h"
#include "data/video_frames.h"

namespace motif::data {
namespace fs = std::filesystem;

Representation Representation::parse(const std::string& name) {
  Representation r;
  if (name == "traj") return r;
  if (name == "raw") {
    r.kind = RepresentationKind::kRaw;
    return r;
  }
  if (name == "flow") {
    r.kind = RepresentationKind::kFlow;
    return r;
  }
  for (int n : {2, 4, 9}) {
    if (name == "storyboard-" + std::to_string(n)) {
      r.kind = RepresentationKind::kStoryboard;
      r.keyframes = n;
      return r;
    }
  }
  throw ConfigError(fmt::format("representation: expected traj|raw|flow|storyboard-2|storyboard-4|"
                                "storyboard-9, got \"{}\"", name));
}

std::string Representation::name() const {
  switch (kind) {
    case RepresentationKind::kTraj: return "traj";
    case RepresentationKind::kRaw: return "raw";
    case RepresentationKind::kFlow: return "flow";
    case RepresentationKind::kStoryboard: return "storyboard-" + std::to_string(keyframes);
  }
  return "?";
}

bool Representation::needs_video() const {
  return kind == RepresentationKind::kFlow || kind == RepresentationKind::kStoryboard;
}

namespace {

cv::Mat read_last_frame(const Demo& d) {
  if (!d.last_frame.empty() && fs::exists(d.last_frame)) return read_rgb_image(d.last_frame);
  if (!d.video.empty() && fs::exists(d.video)) {
    log_warn("demo {}: last frame {} missing; using the last frame of {}", d.id,
             d.last_frame.empty() ? "(not given)" : d.last_frame, d.video);
    return read_frames(d.video, 1).back();
  }
  throw DataError(fmt::format("demo {} ({}): neither the last frame '{}' nor the video '{}' exists",
                              d.id, d.source, d.last_frame, d.video));
}

std::vector<cv::Mat> read_cropped_video(const Demo& d, const RenderOptions& o) {
  if (d.video.empty() || !fs::exists(d.video)) {
    throw DataError(fmt::format("demo {} ({}): video '{}' missing (needed by storyboard/flow)", d.id,
                                d.source, d.video));
  }
  auto frames = read_frames(d.video, o.max_video_frames);
  const cv::Rect crop = choose_square_crop(frames[0].size(), d.trajectory);
  for (auto& f : frames) f = f(crop).clone();
  return frames;
}

}  // namespace

cv::Mat render_source(const Demo& d, const Representation& rep, const RenderOptions& o) {
  switch (rep.kind) {
    case RepresentationKind::kTraj: {
      const cv::Mat last = read_last_frame(d);
      if (d.trajectory.empty()) log_warn("demo {}: empty trajectory; drawing nothing", d.id);
      const int outside = count_outside(d.trajectory, last.size());
      if (outside > 0) {
        log_warn("demo {}: {} of {} trajectory points outside the {}x{} frame; drawn clipped",
                 d.id, outside, d.trajectory.size(), last.cols, last.rows);
      }
      const cv::Rect crop = choose_square_crop(last.size(), d.trajectory);
      return draw_trajectory(last(crop), shift_trajectory(d.trajectory, crop), o.traj);
    }
    case RepresentationKind::kRaw: {
      const cv::Mat last = read_last_frame(d);
      return last(choose_square_crop(last.size(), d.trajectory)).clone();
    }
    case RepresentationKind::kFlow: {
      const auto frames = read_cropped_video(d, o);
      return draw_tracks(frames.back(), track_grid_points(frames, o.flow), o.flow);
    }
    case RepresentationKind::kStoryboard: {
      const auto frames = read_cropped_video(d, o);
      if (static_cast<int>(frames.size()) < rep.keyframes) {
        log_warn("demo {}: {} frames for {} keyframes; repeating the last frame", d.id,
                 frames.size(), rep.keyframes);
      }
      return tile_storyboard(frames, choose_keyframes(frames, rep.keyframes, o.embed));
    }
  }
  throw Error("unreachable representation kind");
}

cv::Mat render_representation(const Demo& d, const Representation& rep, const RenderOptions& o) {
  return resize_square(render_source(d, rep, o), o.image_size);
}

}  // namespace motif::data
