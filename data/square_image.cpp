#include "data/square_image.h"

#include "processor/image_preprocess.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "common/error.h"

namespace motif::data {

cv::Rect choose_square_crop(cv::Size frame, const std::vector<Point2>& trajectory) {
  const int side = std::min(frame.width, frame.height);
  float cx = static_cast<float>(frame.width) / 2.f, cy = static_cast<float>(frame.height) / 2.f;
  if (!trajectory.empty()) {
    float x0 = trajectory[0].x, x1 = x0, y0 = trajectory[0].y, y1 = y0;
    for (const auto& p : trajectory) {
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y);
      y1 = std::max(y1, p.y);
    }
    cx = (x0 + x1) / 2.f;
    cy = (y0 + y1) / 2.f;
  }
  const int left = std::clamp(static_cast<int>(cx - static_cast<float>(side) / 2.f), 0, frame.width - side);
  const int top = std::clamp(static_cast<int>(cy - static_cast<float>(side) / 2.f), 0, frame.height - side);
  return {left, top, side, side};
}

std::vector<Point2> shift_trajectory(const std::vector<Point2>& trajectory, const cv::Rect& crop) {
  std::vector<Point2> out;
  out.reserve(trajectory.size());
  for (const auto& p : trajectory) {
    out.push_back({p.x - static_cast<float>(crop.x), p.y - static_cast<float>(crop.y)});
  }
  return out;
}

cv::Mat resize_square(const cv::Mat& rgb, int size) {
  MOTIF_CHECK(!rgb.empty() && rgb.type() == CV_8UC3, "resize_square: expected an RGB uint8 image");
  MOTIF_CHECK(size > 0, "resize_square: size must be positive, got {}", size);
  // LLaVA-1.5's own preprocessing (expand2square + Pillow-exact bicubic), so a shard image is
  // exactly what CLIPImageProcessor would feed the tower.
  return processor::preprocess_u8(rgb, size);
}

}  // namespace motif::data
