// Per-frame embeddings for storyboard keyframe selection. The paper uses ResNet18 features; the
// frozen CLIP tower can be plugged in as a FrameEmbedder when its weights are given. Without
// weights we use a pixel embedding (pixel_frame_embedding):
//   - a 16x16 grey thumbnail (INTER_AREA), values / 255      -> 256 dims (layout, motion)
//   - an 8-bin histogram per RGB channel, each summing to 1, scaled by 4  -> 24 dims (colour)
// Both parts matter: scene changes move the histogram, an arm moving moves the thumbnail.
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <vector>

namespace motif::data {

using FrameEmbedder = std::function<std::vector<float>(const cv::Mat& rgb)>;

constexpr int kThumbSide = 16;
constexpr int kHistBins = 8;
constexpr float kHistWeight = 4.f;

// 280-dim pixel embedding of an RGB uint8 frame, as described above.
std::vector<float> pixel_frame_embedding(const cv::Mat& rgb);

// Deterministic K-means (farthest-point init from frame 0, Lloyd iterations, ties to the lower
// index). Returns k distinct frame indices in time order: per cluster the member closest to its
// centroid. With fewer distinct frames than k, evenly spaced unused frames fill the gaps; with
// fewer than k frames, the last frame is repeated.
std::vector<int> kmeans_keyframes(const std::vector<std::vector<float>>& embeddings, int k);

}  // namespace motif::data
