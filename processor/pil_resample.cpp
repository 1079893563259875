// Pillow bicubic resampling, step by step:
//  1. Per output index, a window of input taps centred at (i + 0.5) * scale. When shrinking, the
//     kernel is stretched by the scale (antialiasing), so more taps contribute.
//  2. Tap weights are normalised to sum to 1, then turned into 22-bit fixed point.
//  3. Horizontal pass first, into a uint8 image; then the vertical pass on that. Each output
//     value is (2^21 + sum(pixel * weight)) >> 22, clamped to 0..255.
#include "processor/pil_resample.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/error.h"

namespace motif::processor {
namespace {

constexpr int kPrecisionBits = 32 - 8 - 2;  // 22: room for 8-bit values and a sign bit
constexpr double kBicubicSupport = 2.0;

// Keys cubic convolution kernel with a = -0.5 (Pillow's BICUBIC).
double bicubic(double x) {
  constexpr double a = -0.5;
  x = std::fabs(x);
  if (x < 1.0)
    return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
  if (x < 2.0)
    return (((x - 5) * x + 8) * x - 4) * a;
  return 0.0;
}

// Taps of every output index along one axis.
struct Taps {
  int ksize = 0;               // max taps per output index
  std::vector<int> first;      // [out] first input index
  std::vector<int> count;      // [out] number of taps used
  std::vector<int32_t> coeff;  // [out * ksize] fixed-point weights
};

Taps precompute_taps(int in_size, int out_size) {
  const double scale = static_cast<double>(static_cast<float>(in_size)) / out_size;
  const double filterscale = scale < 1.0 ? 1.0 : scale;
  const double support = kBicubicSupport * filterscale;
  Taps t;
  t.ksize = static_cast<int>(std::ceil(support)) * 2 + 1;
  t.first.resize(static_cast<size_t>(out_size));
  t.count.resize(static_cast<size_t>(out_size));
  t.coeff.assign(static_cast<size_t>(out_size) * static_cast<size_t>(t.ksize), 0);
  std::vector<double> w(static_cast<size_t>(t.ksize));
  for (int xx = 0; xx < out_size; ++xx) {
    const double center = (xx + 0.5) * scale;  // box starts at 0
    const double ss = 1.0 / filterscale;
    // Window [xmin, xmax) rounded to the nearest index and clipped to the image.
    int xmin = static_cast<int>(center - support + 0.5);
    if (xmin < 0)
      xmin = 0;
    int xmax = static_cast<int>(center + support + 0.5);
    if (xmax > in_size)
      xmax = in_size;
    const int n = xmax - xmin;
    double sum = 0.0;
    for (int x = 0; x < n; ++x) {
      w[static_cast<size_t>(x)] = bicubic((x + xmin - center + 0.5) * ss);
      sum += w[static_cast<size_t>(x)];
    }
    int32_t* k = &t.coeff[static_cast<size_t>(xx) * static_cast<size_t>(t.ksize)];
    for (int x = 0; x < n; ++x) {
      const double v = sum != 0.0 ? w[static_cast<size_t>(x)] / sum : w[static_cast<size_t>(x)];
      // Round half away from zero, truncating like a C cast.
      k[x] = static_cast<int32_t>(v < 0 ? -0.5 + v * (1 << kPrecisionBits)
                                        : 0.5 + v * (1 << kPrecisionBits));
    }
    t.first[static_cast<size_t>(xx)] = xmin;
    t.count[static_cast<size_t>(xx)] = n;
  }
  return t;
}

// Fixed-point sum back to uint8: drop the fraction (floor), clamp to 0..255.
uint8_t clip8(int64_t acc) {
  if (acc < 0)
    return 0;
  const int64_t v = acc >> kPrecisionBits;
  return static_cast<uint8_t>(v > 255 ? 255 : v);
}

constexpr int64_t kHalf = int64_t{1} << (kPrecisionBits - 1);

// [h, in_w, c] -> [h, out_w, c]
cv::Mat resample_horizontal(const cv::Mat& src, int out_w) {
  const Taps t = precompute_taps(src.cols, out_w);
  const int c = src.channels();
  cv::Mat dst(src.rows, out_w, src.type());
  for (int y = 0; y < src.rows; ++y) {
    const uint8_t* in = src.ptr<uint8_t>(y);
    uint8_t* out = dst.ptr<uint8_t>(y);
    for (int xx = 0; xx < out_w; ++xx) {
      const int32_t* k = &t.coeff[static_cast<size_t>(xx) * static_cast<size_t>(t.ksize)];
      const int xmin = t.first[static_cast<size_t>(xx)];
      for (int ch = 0; ch < c; ++ch) {
        int64_t acc = kHalf;
        for (int x = 0; x < t.count[static_cast<size_t>(xx)]; ++x) {
          acc += int64_t{in[(xmin + x) * c + ch]} * k[x];
        }
        out[xx * c + ch] = clip8(acc);
      }
    }
  }
  return dst;
}

// [in_h, w, c] -> [out_h, w, c]
cv::Mat resample_vertical(const cv::Mat& src, int out_h) {
  const Taps t = precompute_taps(src.rows, out_h);
  const int row_len = src.cols * src.channels();
  cv::Mat dst(out_h, src.cols, src.type());
  for (int yy = 0; yy < out_h; ++yy) {
    const int32_t* k = &t.coeff[static_cast<size_t>(yy) * static_cast<size_t>(t.ksize)];
    const int ymin = t.first[static_cast<size_t>(yy)];
    uint8_t* out = dst.ptr<uint8_t>(yy);
    for (int i = 0; i < row_len; ++i) {
      int64_t acc = kHalf;
      for (int y = 0; y < t.count[static_cast<size_t>(yy)]; ++y) {
        acc += int64_t{src.ptr<uint8_t>(ymin + y)[i]} * k[y];
      }
      out[i] = clip8(acc);
    }
  }
  return dst;
}

}  // namespace

cv::Mat pil_resize_bicubic(const cv::Mat& src, int width, int height) {
  MOTIF_CHECK(src.depth() == CV_8U && !src.empty(),
              "pil_resize_bicubic: expected a non-empty "
              "8-bit image, got depth {} size {}x{}",
              src.depth(),
              src.cols,
              src.rows);
  MOTIF_CHECK(width > 0 && height > 0, "pil_resize_bicubic: bad target size {}x{}", width, height);
  // Like Pillow: a pass runs only when its axis changes; same size is a copy.
  cv::Mat out = src;
  if (width != src.cols)
    out = resample_horizontal(out, width);
  if (height != src.rows)
    out = resample_vertical(out, height);
  return out.data == src.data ? src.clone() : out;
}

}  // namespace motif::processor
