#include "data/traj_overlay.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace motif::data {
namespace {
cv::Point to_pixel(const Point2& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}
}  // namespace

cv::Scalar traj_segment_colour(int i, int segments) {
  const double t = segments <= 1 ? 1.0 : static_cast<double>(i) / (segments - 1);
  const double rb = std::round(255.0 * (1.0 - t));
  return {rb, 255.0, rb};
}

cv::Mat draw_trajectory(const cv::Mat& rgb, const std::vector<Point2>& trajectory,
                        const TrajStyle& style) {
  cv::Mat out = rgb.clone();
  if (trajectory.empty()) return out;
  const int segments = static_cast<int>(trajectory.size()) - 1;
  for (int i = 0; i < segments; ++i) {
    cv::line(out, to_pixel(trajectory[i]), to_pixel(trajectory[i + 1]),
             traj_segment_colour(i, segments), style.thickness, cv::LINE_8);
  }
  cv::circle(out, to_pixel(trajectory.back()), style.dot_radius, cv::Scalar(255, 0, 0), cv::FILLED,
             cv::LINE_8);
  return out;
}

int count_outside(const std::vector<Point2>& trajectory, cv::Size frame) {
  int n = 0;
  for (const auto& p : trajectory) {
    if (p.x < 0 || p.y < 0 || p.x >= static_cast<float>(frame.width) ||
        p.y >= static_cast<float>(frame.height)) {
      ++n;
    }
  }
  return n;
}

}  // namespace motif::data
