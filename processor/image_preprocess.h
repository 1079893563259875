// LLaVA-1.5 image preprocessing up to the uint8 image CLIPImageProcessor rescales (spec section 5):
// decode to RGB, expand2square with the CLIP-mean background (llava/mm_utils.py), then
// CLIPImageProcessor's resize of the shortest edge (PIL bicubic) and center crop. OpenCV only.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace motif::processor {

// tuple(int(m * 255) for m in OPENAI_CLIP_MEAN): truncated, not rounded.
constexpr std::array<uint8_t, 3> kClipBackground{122, 116, 104};

// Decodes an image file to CV_8UC3 in RGB order, like PIL's Image.open(path).convert("RGB"):
// grey is replicated, alpha is dropped (not composited), EXIF orientation is ignored.
// Throws DataError naming the file when it is missing, undecodable or not 8-bit.
cv::Mat load_rgb(const std::string& path);
// The same decoding of bytes already in memory (an upload); `label` names them in errors
// (load_rgb passes "image '<path>'").
cv::Mat decode_rgb(const std::string& bytes, const std::string& label);

// Pads a W x H image to a max(W, H) square of `background`, pasted at (0, (W - H) / 2) when wide
// or ((H - W) / 2, 0) when tall. Square images are returned unchanged (a copy).
cv::Mat expand2square(const cv::Mat& rgb, const std::array<uint8_t, 3>& background);

// CLIPImageProcessor resize: the shortest edge becomes `size`, the long one int(size * long /
// short), through Pillow-exact bicubic.
cv::Mat resize_shortest_edge(const cv::Mat& rgb, int size);

// Crops the central size x size window (top = (H - size) / 2, left = (W - size) / 2).
cv::Mat center_crop(const cv::Mat& rgb, int size);

// expand2square + resize_shortest_edge + center_crop: [size, size, 3] uint8 RGB.
cv::Mat preprocess_u8(const cv::Mat& rgb, int size);

}  // namespace motif::processor
