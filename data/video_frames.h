// Reading demonstration frames: a frame folder (PNG/JPG, natural name order) or a video file
// (OpenCV FFMPEG). Frames are RGB uint8 (CV_8UC3). Every failure is a DataError naming the file.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace motif::data {

// imread as RGB; DataError naming the file when missing or undecodable.
cv::Mat read_rgb_image(const std::string& path);
// The same decoding (IMREAD_COLOR: EXIF orientation applied) of bytes in memory; `label` names
// them in errors (read_rgb_image passes the path).
cv::Mat decode_rgb_image(const std::string& bytes, const std::string& label);

// All frames of `video` (folder or file), or at most `max_frames` evenly spaced ones that always
// include the first and the last (max_frames <= 0: all). DataError when none can be read.
std::vector<cv::Mat> read_frames(const std::string& video, int max_frames = 0);

// An RGB image encoded as `ext` (".png", or any imwrite extension), the bytes write_rgb_image
// writes; DataError naming `label` on failure.
std::string encode_rgb_image(const cv::Mat& rgb, const std::string& ext, const std::string& label);

// Writes an RGB image as PNG (or any imwrite extension), atomically; DataError on failure.
void write_rgb_image(const std::string& path, const cv::Mat& rgb);

}  // namespace motif::data
