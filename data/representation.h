// Motion representations (MotIF paper, Sec. 4): traj | raw | flow | storyboard-{2,4,9}. All start
// from the same square crop (square_image.h) at the source resolution; the result is resized to
// image_size x image_size RGB uint8 at the very end.
//
// Usage:
//   auto rep = Representation::parse("storyboard-4");
//   cv::Mat img = render_representation(demo, rep, {/*image_size=*/336});
#pragma once

#include <opencv2/core.hpp>

#include <string>

#include "data/flow_tracks.h"
#include "data/frame_embedding.h"
#include "data/manifest.h"
#include "data/traj_overlay.h"

namespace motif::data {

enum class RepresentationKind { kTraj, kRaw, kFlow, kStoryboard };

struct Representation {
  RepresentationKind kind = RepresentationKind::kTraj;
  int keyframes = 0;  // storyboard only: 2, 4 or 9

  // "traj", "raw", "flow", "storyboard-2|4|9"; anything else is a ConfigError listing them.
  static Representation parse(const std::string& name);
  std::string name() const;
  bool needs_video() const;
};

struct RenderOptions {
  int image_size = 336;
  int max_video_frames = 64;  // storyboard/flow read at most this many evenly spaced frames
  TrajStyle traj;
  FlowOptions flow;
  FrameEmbedder embed = pixel_frame_embedding;
};

// Renders one demo. Defined behaviour for messy inputs (warnings carry the demo id):
//  - last_frame missing but a video given: the video's last frame is used (warning);
//  - points outside the frame: drawn clipped (warning with the count);
//  - empty trajectory with `traj`: the last frame without overlay (warning);
//  - storyboard/flow without a readable video, or no readable frame at all: DataError.
cv::Mat render_representation(const Demo& demo, const Representation& rep,
                              const RenderOptions& options);

// traj or raw from a last frame already decoded (an upload) and its trajectory: exactly what
// render_representation draws for a demo with that last frame. DataError naming `id` for the
// representations that need the video (storyboard, flow).
cv::Mat render_from_last_frame(const cv::Mat& last_rgb, const std::vector<Point2>& trajectory,
                               const Representation& rep, const RenderOptions& options, const std::string& id);

// Same, at the source resolution before the final resize (used by the example script).
cv::Mat render_source(const Demo& demo, const Representation& rep, const RenderOptions& options);

}  // namespace motif::data
