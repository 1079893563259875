#include "serve/image_header.h"

#include <fmt/format.h>

#include "serve/api_error.h"

namespace motif::serve {
namespace {

uint32_t big_endian(std::string_view b, size_t at, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = v << 8 | static_cast<uint8_t>(b[at + static_cast<size_t>(i)]);
  return v;
}

ImageHeader png_header(std::string_view b, const std::string& field) {
  // 8-byte signature, then the first chunk: length (4), "IHDR", width (4), height (4).
  if (b.size() < 24 || b.substr(12, 4) != "IHDR") {
    bad_request(fmt::format("'{}': PNG cut short or without its IHDR header ({} bytes)", field, b.size()));
  }
  return {ImageFormat::kPng, big_endian(b, 16, 4), big_endian(b, 20, 4)};
}

// Start-of-frame markers carry the size: C0..CF except DHT (C4), JPG (C8) and DAC (CC).
bool is_start_of_frame(uint8_t marker) {
  return marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
}

ImageHeader jpeg_header(std::string_view b, const std::string& field) {
  size_t at = 2;  // after SOI (FF D8)
  while (at + 4 <= b.size()) {
    if (static_cast<uint8_t>(b[at]) != 0xff) break;
    const auto marker = static_cast<uint8_t>(b[at + 1]);
    if (marker == 0xff) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd8)) {  // TEM, RSTn, SOI: no length
      at += 2;
      continue;
    }
    if (marker == 0xda || marker == 0xd9) break;  // scan data or end before any frame header
    const uint32_t length = big_endian(b, at + 2, 2);
    if (length < 2) break;
    if (is_start_of_frame(marker)) {
      if (at + 9 > b.size() || length < 7) break;
      return {ImageFormat::kJpeg, big_endian(b, at + 7, 2), big_endian(b, at + 5, 2)};
    }
    at += 2 + length;
  }
  bad_request(fmt::format("'{}': JPEG without a readable frame header (cut short or corrupt, {} bytes)", field, b.size()));
}

}  // namespace

ImageHeader read_image_header(std::string_view b, const std::string& field) {
  if (b.size() >= 8 && b.substr(0, 8) == std::string_view("\x89PNG\r\n\x1a\n", 8)) return png_header(b, field);
  if (b.size() >= 3 && static_cast<uint8_t>(b[0]) == 0xff && static_cast<uint8_t>(b[1]) == 0xd8 &&
      static_cast<uint8_t>(b[2]) == 0xff) {
    return jpeg_header(b, field);
  }
  if (b.empty()) bad_request(fmt::format("'{}': empty image", field));
  bad_request(fmt::format("'{}': not a PNG or JPEG image ({} bytes; starts with {:02x} {:02x})", field, b.size(),
                          static_cast<uint8_t>(b[0]), b.size() > 1 ? static_cast<uint8_t>(b[1]) : 0));
}

ImageHeader check_image(std::string_view bytes, int64_t max_pixels, const std::string& field) {
  const auto h = read_image_header(bytes, field);
  if (h.width <= 0 || h.height <= 0) {
    bad_request(fmt::format("'{}': the image header claims {} x {} pixels", field, h.width, h.height));
  }
  if (h.width * h.height > max_pixels) {
    too_large(fmt::format("'{}': {} x {} pixels is over the limit of {} pixels (--max-pixels)", field, h.width,
                          h.height, max_pixels));
  }
  return h;
}

}  // namespace motif::serve
