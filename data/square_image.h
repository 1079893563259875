// Square crops at the source resolution and the final resize to --image-size.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "data/manifest.h"

namespace motif::data {

// The square crop used by every representation: side = min(width, height), placed along the
// long axis so that it is centred on the trajectory's bounding box (frame centre without a
// trajectory), clamped to the frame.
cv::Rect choose_square_crop(cv::Size frame, const std::vector<Point2>& trajectory);

// Trajectory in crop coordinates.
std::vector<Point2> shift_trajectory(const std::vector<Point2>& trajectory, const cv::Rect& crop);

// Pads a non-square image to a square with LLaVA's mean colour (122, 116, 104), centred, then
// resizes to size x size with Pillow-exact bicubic (processor::preprocess_u8).
cv::Mat resize_square(const cv::Mat& rgb, int size);

}  // namespace motif::data
