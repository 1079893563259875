// CLIPImageProcessor's rescale + normalize of the preprocessed uint8 image into the tower input.
// transformers 4.40 image_transforms: rescale casts (u8 as float64 * (1/255)) to float32, then
// normalize computes (x - mean) / std in float32 with float32 mean and std (exact vs HF, diff 0).
#pragma once

#include <array>

#include <ATen/core/Tensor.h>
#include <opencv2/core.hpp>

namespace motif::processor {

// OPENAI_CLIP_MEAN / OPENAI_CLIP_STD (RGB).
constexpr std::array<double, 3> kClipMean{0.48145466, 0.4578275, 0.40821073};
constexpr std::array<double, 3> kClipStd{0.26862954, 0.26130258, 0.27577711};

// [S, S, 3] CV_8UC3 RGB -> [3, S, S] float32, channels first.
at::Tensor pixel_values(const cv::Mat& rgb_u8);

// [H, W, 3] CV_8UC3 -> [H, W, 3] uint8 tensor (a copy).
at::Tensor mat_to_u8_tensor(const cv::Mat& rgb_u8);

}  // namespace motif::processor
