#include "processor/image_preprocess.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/image_limits.h"
#include "common/strings.h"
#include "processor/pil_resample.h"

namespace motif::processor {

cv::Mat load_rgb(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw DataError(fmt::format("image '{}' does not exist or is not a file", path));
  }
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw DataError(fmt::format("image '{}' could not be read", path));
  return decode_rgb(bytes, fmt::format("image '{}'", path));
}

cv::Mat decode_rgb(const std::string& bytes, const std::string& label) {
  // IMREAD_UNCHANGED keeps the channel count and, like PIL, ignores EXIF orientation.
  cv::Mat raw;
  try {
    raw = cv::imdecode(cv::_InputArray(bytes.data(), static_cast<int>(bytes.size())), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {  // e.g. a header claiming more than the pixel limit
    throw DataError(fmt::format("{} could not be decoded (more than {} pixels, or corrupt): {}", label,
                                kMaxImagePixels, first_line(e.what())));
  }
  if (raw.empty()) {
    throw DataError(
        fmt::format("{} could not be decoded (corrupt, unsupported format, or more than {} pixels)", label,
                    kMaxImagePixels));
  }
  if (raw.depth() != CV_8U) {
    throw DataError(fmt::format("{}: expected 8 bits per channel, got OpenCV depth {}", label, raw.depth()));
  }
  cv::Mat rgb;
  switch (raw.channels()) {
    case 1:
      cv::cvtColor(raw, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(raw, rgb, cv::COLOR_BGRA2RGB);
      break;
    default:
      throw DataError(fmt::format("{}: expected 1, 3 or 4 channels, got {}", label, raw.channels()));
  }
  return rgb;
}

cv::Mat expand2square(const cv::Mat& rgb, const std::array<uint8_t, 3>& background) {
  MOTIF_CHECK(rgb.type() == CV_8UC3, "expand2square: expected CV_8UC3, got type {}", rgb.type());
  const int w = rgb.cols;
  const int h = rgb.rows;
  if (w == h)
    return rgb.clone();
  const int side = std::max(w, h);
  cv::Mat canvas(side, side, CV_8UC3, cv::Scalar(background[0], background[1], background[2]));
  const int x = w > h ? 0 : (h - w) / 2;
  const int y = w > h ? (w - h) / 2 : 0;
  rgb.copyTo(canvas(cv::Rect(x, y, w, h)));
  return canvas;
}

cv::Mat resize_shortest_edge(const cv::Mat& rgb, int size) {
  MOTIF_CHECK(size > 0, "resize_shortest_edge: size must be positive, got {}", size);
  const int w = rgb.cols;
  const int h = rgb.rows;
  const int short_side = std::min(w, h);
  const int long_side = std::max(w, h);
  // transformers get_resize_output_image_size(default_to_square=False): int() truncation.
  const int new_long = static_cast<int>(static_cast<double>(size) * long_side / short_side);
  const int new_w = w <= h ? size : new_long;
  const int new_h = w <= h ? new_long : size;
  return pil_resize_bicubic(rgb, new_w, new_h);
}

cv::Mat center_crop(const cv::Mat& rgb, int size) {
  MOTIF_CHECK(rgb.cols >= size && rgb.rows >= size,
              "center_crop: image {}x{} is smaller than the crop {}",
              rgb.cols,
              rgb.rows,
              size);
  const int top = (rgb.rows - size) / 2;
  const int left = (rgb.cols - size) / 2;
  return rgb(cv::Rect(left, top, size, size)).clone();
}

cv::Mat preprocess_u8(const cv::Mat& rgb, int size) {
  return center_crop(resize_shortest_edge(expand2square(rgb, kClipBackground), size), size);
}

}  // namespace motif::processor
