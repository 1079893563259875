#include "processor/pixel_values.h"

#include <torch/torch.h>

#include "common/error.h"

namespace motif::processor {

at::Tensor pixel_values(const cv::Mat& rgb_u8) {
  MOTIF_CHECK(
      rgb_u8.type() == CV_8UC3, "pixel_values: expected CV_8UC3, got type {}", rgb_u8.type());
  const int h = rgb_u8.rows;
  const int w = rgb_u8.cols;
  auto out = torch::empty({3, h, w}, torch::kFloat32);  // (3, H, W)
  float* dst = out.data_ptr<float>();
  const double rescale = 1.0 / 255.0;  // HF multiplies by the Python float 1/255
  for (int c = 0; c < 3; ++c) {
    const float mean = static_cast<float>(kClipMean[static_cast<size_t>(c)]);
    const float stdev = static_cast<float>(kClipStd[static_cast<size_t>(c)]);
    float* plane = dst + static_cast<ptrdiff_t>(c) * h * w;
    for (int y = 0; y < h; ++y) {
      const uint8_t* row = rgb_u8.ptr<uint8_t>(y);
      for (int x = 0; x < w; ++x) {
        const float v = static_cast<float>(row[x * 3 + c] * rescale);
        plane[y * w + x] = (v - mean) / stdev;
      }
    }
  }
  return out;
}

at::Tensor mat_to_u8_tensor(const cv::Mat& rgb_u8) {
  MOTIF_CHECK(
      rgb_u8.type() == CV_8UC3, "mat_to_u8_tensor: expected CV_8UC3, got type {}", rgb_u8.type());
  const cv::Mat dense = rgb_u8.isContinuous() ? rgb_u8 : rgb_u8.clone();
  return torch::from_blob(dense.data, {dense.rows, dense.cols, 3}, torch::kUInt8).clone();
}

}  // namespace motif::processor
