// The MotIF representation: the point-of-interest trajectory drawn on the last frame, at the
// source resolution (after the square crop, before resizing). Segment i of S = n-1 segments has
// colour lerp(white, green, t), t = i / (S-1) (t = 1 for a single segment), thickness 5, no
// anti-aliasing; the last point gets a filled red dot of radius 10 on top. RGB order.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "data/manifest.h"

namespace motif::data {

struct TrajStyle {
  int thickness = 5;
  int dot_radius = 10;
};

// Colour (RGB) of segment i of `segments` segments.
cv::Scalar traj_segment_colour(int i, int segments);

// Draws onto a copy of `rgb`. An empty trajectory returns the copy unchanged.
cv::Mat draw_trajectory(const cv::Mat& rgb, const std::vector<Point2>& trajectory,
                        const TrajStyle& style = {});

// Number of points outside [0, width) x [0, height).
int count_outside(const std::vector<Point2>& trajectory, cv::Size frame);

}  // namespace motif::data
