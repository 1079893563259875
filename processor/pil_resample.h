// Pillow-exact antialiased bicubic resize of 8-bit images: the algorithm of Pillow's
// src/libImaging/Resample.c (precompute_coeffs, normalize_coeffs_8bpc and the 8bpc horizontal and
// vertical passes), re-derived here. Needed because CLIPImageProcessor resizes with
// PIL.Image.resize(BICUBIC); OpenCV INTER_CUBIC (a = -0.75, no antialiasing) differs.
#pragma once

#include <opencv2/core.hpp>

namespace motif::processor {

// Resizes an 8-bit image with any channel count (CV_8UC1..4) to width x height, bit-identical to
// PIL's Image.resize((width, height), Image.BICUBIC) with no box and no reducing_gap.
cv::Mat pil_resize_bicubic(const cv::Mat& src, int width, int height);

}  // namespace motif::processor
