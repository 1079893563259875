// The size an uploaded image claims, read from its PNG or JPEG header before anything decodes it,
// so a decompression bomb (a small file claiming 100,000 x 100,000 pixels) is refused without
// allocating its pixels. Torch- and OpenCV-free (fuzzed: tests/fuzz/targets/serve_request.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace motif::serve {

enum class ImageFormat { kPng, kJpeg };

struct ImageHeader {
  ImageFormat format = ImageFormat::kPng;
  int64_t width = 0, height = 0;
};

// 400 naming `field` when the bytes are neither PNG nor JPEG or the header is cut short.
ImageHeader read_image_header(std::string_view bytes, const std::string& field);

// read_image_header, then 413 when width x height exceeds max_pixels.
ImageHeader check_image(std::string_view bytes, int64_t max_pixels, const std::string& field);

}  // namespace motif::serve
