// processor/image_preprocess + pil_resample + pixel_values against preprocess_golden.safetensors
// (transformers 4.40 CLIPImageProcessor on PIL, LLaVA expand2square), from tests/fixtures images.
#include "processor/image_preprocess.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <torch/torch.h>

#include "common/error.h"
#include "processor/pil_resample.h"
#include "processor/pixel_values.h"
#include "tests/support/test_support.h"
#include "weights/safetensors.h"

namespace motif::processor {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kImages = {"img0_landscape_400x300",
                                          "img1_portrait_48x80",
                                          "img2_wide_90x30",
                                          "input0_random_40x32",
                                          "input1_random_30x45"};

std::shared_ptr<weights::SafetensorsFile> golden() {
  return weights::SafetensorsFile::open(test::fixture("hf-tiny/preprocess_golden.safetensors"));
}

cv::Mat load_fixture_image(const std::string& name) {
  return load_rgb(test::fixture("hf-tiny/images/" + name + ".png"));
}

// Bit-exact uint8 comparison; on failure reports the count of differing values and the worst one.
::testing::AssertionResult same_u8(const std::string& name,
                                   const cv::Mat& actual,
                                   const at::Tensor& expected) {
  const auto a = mat_to_u8_tensor(actual).to(torch::kInt32);
  const auto e = expected.to(torch::kInt32);
  if (a.sizes() != e.sizes()) {
    return ::testing::AssertionFailure() << name << ": shape " << a.sizes() << " vs " << e.sizes();
  }
  const auto d = (a - e).abs();
  const auto n_diff = (d > 0).sum().item<int64_t>();
  if (n_diff == 0)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << name << ": " << n_diff << " values differ, max diff " << d.max().item<int>()
         << " at flat index " << d.reshape(-1).argmax().item<int64_t>();
}

TEST(ImagePreprocess, ResizedU8MatchesEveryGolden) {
  auto g = golden();
  int checked = 0;
  for (const auto& name : kImages) {
    const cv::Mat rgb = load_fixture_image(name);
    for (int size : {28, 56, 336}) {
      const std::string key = name + ".s" + std::to_string(size) + ".resized_u8";
      if (!g->contains(key))
        continue;
      EXPECT_TRUE(same_u8(key, preprocess_u8(rgb, size), g->tensor(key)));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);  // 5 images at 28, 3 at 336
}

TEST(ImagePreprocess, ExpandedU8MatchesEveryGolden) {
  auto g = golden();
  int checked = 0;
  for (const auto& name : kImages) {
    const std::string key = name + ".expanded_u8";
    if (!g->contains(key))
      continue;
    EXPECT_TRUE(
        same_u8(key, expand2square(load_fixture_image(name), kClipBackground), g->tensor(key)));
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

TEST(ImagePreprocess, PixelValuesExactAt28) {
  auto g = golden();
  for (const auto& name : kImages) {
    const std::string key = name + ".s28.pixel_values";
    ASSERT_TRUE(g->contains(key)) << key;
    const auto pv = pixel_values(preprocess_u8(load_fixture_image(name), 28));  // (3, 28, 28)
    EXPECT_EQ(pv.scalar_type(), torch::kFloat32);
    EXPECT_TRUE(test::all_close(key, pv, g->tensor(key), /*atol=*/0.0));
  }
}

TEST(ImagePreprocess, Expand2SquarePasteOffsets) {
  // 4 wide x 2 tall: rows 1..2 of a 4x4 canvas; 1 wide x 3 tall: column 1 of a 3x3 canvas.
  cv::Mat wide(2, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat sq = expand2square(wide, kClipBackground);
  ASSERT_EQ(sq.rows, 4);
  EXPECT_EQ(sq.at<cv::Vec3b>(0, 0), cv::Vec3b(122, 116, 104));
  EXPECT_EQ(sq.at<cv::Vec3b>(1, 0), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(sq.at<cv::Vec3b>(2, 3), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(sq.at<cv::Vec3b>(3, 0), cv::Vec3b(122, 116, 104));
  cv::Mat tall(3, 1, CV_8UC3, cv::Scalar(9, 9, 9));
  const cv::Mat sq2 = expand2square(tall, kClipBackground);
  EXPECT_EQ(sq2.at<cv::Vec3b>(0, 0), cv::Vec3b(122, 116, 104));
  EXPECT_EQ(sq2.at<cv::Vec3b>(2, 1), cv::Vec3b(9, 9, 9));
  EXPECT_EQ(sq2.at<cv::Vec3b>(0, 2), cv::Vec3b(122, 116, 104));
}

TEST(ImagePreprocess, PilResizeKeepsConstantImage) {
  cv::Mat flat(30, 90, CV_8UC3, cv::Scalar(200, 10, 77));
  const cv::Mat r = pil_resize_bicubic(flat, 17, 41);
  ASSERT_EQ(r.cols, 17);
  ASSERT_EQ(r.rows, 41);
  const cv::Mat expected(41, 17, CV_8UC3, cv::Scalar(200, 10, 77));
  EXPECT_EQ(cv::norm(r, expected, cv::NORM_INF), 0.0);
}

TEST(ImagePreprocess, LoadRgbChannelOrderGreyAndAlpha) {
  const std::string dir = test::temp_dir("img");
  cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(10, 20, 30));  // B=10 G=20 R=30
  ASSERT_TRUE(cv::imwrite(dir + "/c.png", bgr));
  EXPECT_EQ(load_rgb(dir + "/c.png").at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
  cv::Mat grey(2, 2, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite(dir + "/g.png", grey));
  const cv::Mat g = load_rgb(dir + "/g.png");
  EXPECT_EQ(g.type(), CV_8UC3);
  EXPECT_EQ(g.at<cv::Vec3b>(1, 1), cv::Vec3b(77, 77, 77));
  cv::Mat bgra(2, 2, CV_8UC4, cv::Scalar(1, 2, 3, 0));  // fully transparent: alpha dropped
  ASSERT_TRUE(cv::imwrite(dir + "/a.png", bgra));
  EXPECT_EQ(load_rgb(dir + "/a.png").at<cv::Vec3b>(0, 1), cv::Vec3b(3, 2, 1));
}

TEST(ImagePreprocess, MissingImageIsDataErrorNamingFile) {
  try {
    load_rgb("/nonexistent/frame.png");
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/frame.png"));
  }
}

TEST(ImagePreprocess, CorruptImageIsDataErrorNamingFile) {
  const std::string path = test::temp_dir("img") + "/broken.png";
  std::ofstream(path) << "\x89PNG but not really";
  try {
    load_rgb(path);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("could not be decoded"));
  }
}

}  // namespace
}  // namespace motif::processor
