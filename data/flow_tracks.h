// flow: keypoints on a regular grid of the first frame, tracked frame to frame with OpenCV's
// pyramidal Lucas-Kanade. A point survives a step when the forward and the backward flow both
// succeed and the backward-tracked point lands within fb_max_error px of where it started; a
// lost track stops growing. Tracks that moved (path length >= min_motion) are drawn on the last
// frame, track i in rainbow hue 180 * i / n_tracks (OpenCV HSV), 2 px polylines.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace motif::data {

struct FlowOptions {
  int grid = 12;             // grid x grid keypoints, at cell centres
  int max_level = 3;         // pyramid levels
  int window = 15;           // LK window side
  float fb_max_error = 1.f;  // forward-backward check, px
  float min_motion = 2.f;    // tracks shorter than this (path length, px) are not drawn
  int thickness = 2;
};

struct Track {
  std::vector<cv::Point2f> points;  // one per frame while alive
  bool lost = false;
};

std::vector<Track> track_grid_points(const std::vector<cv::Mat>& frames_rgb,
                                     const FlowOptions& options = {});

float path_length(const Track& t);

cv::Scalar rainbow_colour(int i, int n);

cv::Mat draw_tracks(const cv::Mat& last_rgb, const std::vector<Track>& tracks,
                    const FlowOptions& options = {});

}  // namespace motif::data
