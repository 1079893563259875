#include "data/storyboard.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace motif::data {

cv::Rect StoryboardLayout::label_rect(int i) const {
  const int r = i / cols, c = i % cols;
  return {margin + c * (tile + margin), margin + r * (label_h + tile + margin), tile, label_h};
}

cv::Rect StoryboardLayout::tile_rect(int i) const {
  const cv::Rect l = label_rect(i);
  return {l.x, l.y + label_h, tile, tile};
}

StoryboardLayout storyboard_layout(int n, int tile) {
  MOTIF_CHECK(n > 0 && tile > 0, "storyboard_layout: n {} and tile {} must be positive", n, tile);
  StoryboardLayout l;
  l.n = n;
  l.cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  l.rows = (n + l.cols - 1) / l.cols;
  l.tile = tile;
  l.label_h = std::max(12, tile / 8);
  l.width = l.cols * tile + (l.cols + 1) * l.margin;
  l.height = l.rows * (l.label_h + tile) + (l.rows + 1) * l.margin;
  return l;
}

std::vector<int> choose_keyframes(const std::vector<cv::Mat>& frames, int n,
                                  const FrameEmbedder& embed) {
  std::vector<std::vector<float>> emb;
  emb.reserve(frames.size());
  for (const auto& f : frames) emb.push_back(embed(f));
  return kmeans_keyframes(emb, n);
}

cv::Mat tile_storyboard(const std::vector<cv::Mat>& frames, const std::vector<int>& keyframes) {
  MOTIF_CHECK(!keyframes.empty(), "tile_storyboard: no keyframes");
  const int tile = frames.at(static_cast<size_t>(keyframes[0])).cols;
  const auto l = storyboard_layout(static_cast<int>(keyframes.size()), tile);
  cv::Mat canvas(l.height, l.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const double scale = (l.label_h - 4) / 22.0;  // Hershey simplex caps are ~22 px at scale 1
  for (int i = 0; i < l.n; ++i) {
    const cv::Mat& f = frames.at(static_cast<size_t>(keyframes[i]));
    MOTIF_CHECK(f.cols == tile && f.rows == tile, "tile_storyboard: frames must be {}x{} squares",
                tile, tile);
    f.copyTo(canvas(l.tile_rect(i)));
    const cv::Rect lr = l.label_rect(i);
    cv::putText(canvas, std::to_string(keyframes[i]), cv::Point(lr.x + 2, lr.y + lr.height - 2),
                cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return canvas;
}

}  // namespace motif::data
