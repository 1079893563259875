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

// traj and raw from the last frame: the square crop (centred on the trajectory), the overlay.
cv::Mat last_frame_source(const cv::Mat& last, const std::vector<Point2>& trajectory, const Representation& rep,
                          const RenderOptions& o, const std::string& id) {
  const cv::Rect crop = choose_square_crop(last.size(), trajectory);
  if (rep.kind == RepresentationKind::kRaw) return last(crop).clone();
  if (trajectory.empty()) log_warn("demo {}: empty trajectory; drawing nothing", id);
  const int outside = count_outside(trajectory, last.size());
  if (outside > 0) {
    log_warn("demo {}: {} of {} trajectory points outside the {}x{} frame; drawn clipped", id, outside,
             trajectory.size(), last.cols, last.rows);
  }
  return draw_trajectory(last(crop), shift_trajectory(trajectory, crop), o.traj);
}

}  // namespace

cv::Mat render_source(const Demo& d, const Representation& rep, const RenderOptions& o) {
  switch (rep.kind) {
    case RepresentationKind::kTraj:
    case RepresentationKind::kRaw:
      return last_frame_source(read_last_frame(d), d.trajectory, rep, o, d.id);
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

cv::Mat render_from_last_frame(const cv::Mat& last_rgb, const std::vector<Point2>& trajectory,
                               const Representation& rep, const RenderOptions& o, const std::string& id) {
  if (rep.needs_video()) {
    throw DataError(fmt::format("{}: the {} representation needs the demo's video, not one frame", id, rep.name()));
  }
  return resize_square(last_frame_source(last_rgb, trajectory, rep, o, id), o.image_size);
}

}  // namespace motif::data
