// storyboard-N: N keyframes (K-means over frame embeddings, one per cluster, time order) tiled in
// a near-square grid: cols = ceil(sqrt(N)), rows = ceil(N / cols); a 2 px white margin around and
// between cells; each cell is a white label strip with the frame index above the tile.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "data/frame_embedding.h"

namespace motif::data {

struct StoryboardLayout {
  int n = 0, cols = 0, rows = 0;
  int tile = 0;     // tile side (square frames)
  int label_h = 0;  // label strip height above each tile
  int margin = 2;
  int width = 0, height = 0;

  // Where tile i (row-major) is drawn, excluding its label strip.
  cv::Rect tile_rect(int i) const;
  // The label strip above tile i.
  cv::Rect label_rect(int i) const;
};

StoryboardLayout storyboard_layout(int n, int tile);

// Keyframe indices chosen from `frames` (see kmeans_keyframes).
std::vector<int> choose_keyframes(const std::vector<cv::Mat>& frames, int n,
                                  const FrameEmbedder& embed = pixel_frame_embedding);

// The tiled storyboard of frames[keyframes[i]] (all square and of equal size), RGB.
cv::Mat tile_storyboard(const std::vector<cv::Mat>& frames, const std::vector<int>& keyframes);

}  // namespace motif::data
