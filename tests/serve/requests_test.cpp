// The API's request layer without a model: base64, the image-header check that refuses
// decompression bombs before decoding, and the JSON/multipart parsing with its 400/413 errors.
#include <gmock/gmock.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "serve/api_error.h"
#include "serve/base64.h"
#include "serve/image_header.h"
#include "serve/requests.h"

namespace motif::serve {
namespace {
using ::testing::HasSubstr;
using nlohmann::json;

std::string encoded(const std::string& ext, int width, int height) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(10, 200, 30));
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, img, bytes));
  return {bytes.begin(), bytes.end()};
}

// A PNG signature and IHDR claiming width x height, and nothing else (a decompression bomb's head).
std::string png_claiming(uint32_t width, uint32_t height) {
  std::string b("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (uint32_t v : {width, height}) {
    for (int s = 24; s >= 0; s -= 8) b += static_cast<char>((v >> s) & 0xff);
  }
  return b + std::string("\x08\x02\0\0\0\0\0\0\0", 9);
}

// The status and message of the ApiError `f` throws.
template <typename F>
std::pair<int, std::string> api_error(F&& f) {
  try {
    f();
  } catch (const ApiError& e) {
    return {e.status(), e.what()};
  }
  return {0, "no error"};
}

TEST(Base64, RoundTripsEveryLength) {
  std::string bytes;
  for (int n = 0; n < 40; ++n) {
    EXPECT_EQ(base64_decode(base64_encode(bytes), "x"), bytes) << n << " bytes";
    bytes += static_cast<char>(n * 37 + 11);
  }
  EXPECT_EQ(base64_encode("Man"), "TWFu");
  EXPECT_EQ(base64_encode("Ma"), "TWE=");
  EXPECT_EQ(base64_decode("data:image/png;base64,TW Fu\n", "x"), "Man");
}

TEST(Base64, RefusesWhatIsNotBase64NamingTheField) {
  auto [status, message] = api_error([] { base64_decode("TWF*", "image"); });
  EXPECT_EQ(status, 400);
  EXPECT_THAT(message, HasSubstr("'image': not base64"));
  EXPECT_EQ(api_error([] { base64_decode("TWFuT", "image"); }).first, 400);     // not whole groups
  EXPECT_EQ(api_error([] { base64_decode("TW=u", "image"); }).first, 400);      // data after padding
  EXPECT_EQ(api_error([] { base64_decode("data:text/plain,hi", "image"); }).first, 400);
}

TEST(ImageHeader, ReadsTheSizeOfPngAndJpeg) {
  const auto png = read_image_header(encoded(".png", 37, 21), "image");
  EXPECT_EQ(png.format, ImageFormat::kPng);
  EXPECT_EQ(png.width, 37);
  EXPECT_EQ(png.height, 21);
  const auto jpg = read_image_header(encoded(".jpg", 64, 48), "image");
  EXPECT_EQ(jpg.format, ImageFormat::kJpeg);
  EXPECT_EQ(jpg.width, 64);
  EXPECT_EQ(jpg.height, 48);
}

TEST(ImageHeader, RefusesBombsBeforeDecodingAndNonImages) {
  auto [status, message] = api_error([] { check_image(png_claiming(100000, 100000), 4096 * 4096, "last_frame"); });
  EXPECT_EQ(status, 413);
  EXPECT_THAT(message, HasSubstr("'last_frame': 100000 x 100000 pixels is over the limit"));
  EXPECT_EQ(check_image(png_claiming(64, 64), 4096, "x").width, 64);
  EXPECT_EQ(api_error([] { check_image("GIF89a....", 100, "image"); }).first, 400);
  EXPECT_EQ(api_error([] { check_image(encoded(".png", 8, 8).substr(0, 20), 100, "image"); }).first, 400);
  EXPECT_EQ(api_error([] { check_image(encoded(".jpg", 8, 8).substr(0, 30), 100, "image"); }).first, 400);
  EXPECT_EQ(api_error([] { check_image("", 100, "image"); }).first, 400);
  EXPECT_EQ(api_error([] { check_image(png_claiming(0, 5), 100, "image"); }).first, 400);
}

json score_body() {
  return {{"task", "shake the bottle"}, {"motions", {"move up", "move down"}},
          {"image", base64_encode(encoded(".png", 16, 16))}};
}

TEST(ScoreRequest, ParsesImageAndTrajectoryBodies) {
  const RequestLimits limits;
  auto r = parse_score_json(score_body().dump(), limits);
  EXPECT_EQ(r.task, "shake the bottle");
  EXPECT_THAT(r.motions, ::testing::ElementsAre("move up", "move down"));
  EXPECT_FALSE(r.input.is_trajectory);
  EXPECT_FALSE(r.threshold.has_value());
  json t = {{"task", "t"}, {"motion", "m"}, {"trajectory", {{1, 2}, {3.5, 4}}},
            {"last_frame", base64_encode(encoded(".jpg", 20, 10))}, {"threshold", 0.3}, {"return_image", true}};
  r = parse_score_json(t.dump(), limits);
  EXPECT_TRUE(r.input.is_trajectory);
  ASSERT_EQ(r.input.trajectory.size(), 2u);
  EXPECT_FLOAT_EQ(r.input.trajectory[1].x, 3.5f);
  EXPECT_EQ(r.motions.size(), 1u);
  EXPECT_DOUBLE_EQ(*r.threshold, 0.3);
  EXPECT_TRUE(r.return_image);
}

TEST(ScoreRequest, EveryMistakeIsA400NamingTheField) {
  const RequestLimits limits;
  auto error_of = [&](const json& body) { return api_error([&] { parse_score_json(body.dump(), limits); }); };
  auto without = [](const char* key) {
    json b = score_body();
    b.erase(key);
    return b;
  };
  EXPECT_THAT(api_error([&] { parse_score_json("{not json", limits); }).second, HasSubstr("not valid JSON"));
  EXPECT_THAT(api_error([&] { parse_score_json("[1]", limits); }).second, HasSubstr("must be a JSON object"));
  EXPECT_THAT(error_of(without("task")).second, HasSubstr("'task' is missing"));
  EXPECT_THAT(error_of(without("motions")).second, HasSubstr("'motions' is missing"));
  EXPECT_THAT(error_of(without("image")).second, HasSubstr("'image' is missing"));
  json b = score_body();
  b["motions"] = {"ok", 3};
  EXPECT_THAT(error_of(b).second, HasSubstr("'motions[1]' must be a string"));
  b = score_body();
  b["motions"] = json::array();
  EXPECT_EQ(error_of(b).first, 400);
  b = score_body();
  b["threshold"] = 1.5;
  EXPECT_THAT(error_of(b).second, HasSubstr("outside [0, 1]"));
  b = score_body();
  b["trajectory"] = {{1, 2}};
  EXPECT_THAT(error_of(b).second, HasSubstr("not both"));
  b = without("image");
  b["trajectory"] = {{1, 2}, {3}};
  b["last_frame"] = base64_encode(encoded(".png", 4, 4));
  EXPECT_THAT(error_of(b).second, HasSubstr("'trajectory[1]' must be [x, y]"));
  b = score_body();
  b["image"] = base64_encode("plain text, not an image");
  EXPECT_THAT(error_of(b).second, HasSubstr("not a PNG or JPEG"));
  b = score_body();
  b["task"] = std::string(5000, 'x');
  EXPECT_THAT(error_of(b).second, HasSubstr("at most 4096"));
}

TEST(ScoreRequest, LimitsAre413) {
  RequestLimits limits;
  json b = score_body();
  b["motions"] = std::vector<std::string>(10000, "move up");
  auto [status, message] = api_error([&] { parse_score_json(b.dump(), limits); });
  EXPECT_EQ(status, 413);
  EXPECT_THAT(message, HasSubstr("10000 motion descriptions"));
  b = score_body();
  b["image"] = base64_encode(png_claiming(50000, 50000));
  EXPECT_EQ(api_error([&] { parse_score_json(b.dump(), limits); }).first, 413);
}

TEST(ScoreRequest, AFormGivesWhatTheJsonGives) {
  const RequestLimits limits;
  const std::string png = encoded(".png", 16, 16);
  FormFields f{{"task", "shake the bottle"}, {"motion", "move up"}, {"motion", "move down"}, {"image", png},
               {"threshold", "0.25"}};
  auto r = parse_score_form(f, limits);
  EXPECT_EQ(r.task, "shake the bottle");
  EXPECT_THAT(r.motions, ::testing::ElementsAre("move up", "move down"));
  EXPECT_EQ(r.input.image, png);
  EXPECT_DOUBLE_EQ(*r.threshold, 0.25);
  FormFields t{{"task", "t"}, {"motions", "[\"a\", \"b\"]"}, {"last_frame", png}, {"trajectory", "{\"trajectory\": [[1, 2]]}"}};
  r = parse_score_form(t, limits);
  EXPECT_TRUE(r.input.is_trajectory);
  EXPECT_EQ(r.motions.size(), 2u);
  EXPECT_EQ(r.input.trajectory.size(), 1u);
  EXPECT_THAT(api_error([&] { parse_score_form({{"motion", "m"}, {"image", png}}, limits); }).second,
              HasSubstr("'task' is missing"));
  EXPECT_THAT(api_error([&] { parse_score_form({{"task", "t"}, {"task", "u"}, {"motion", "m"}, {"image", png}}, limits); }).second,
              HasSubstr("given 2 times"));
  EXPECT_EQ(api_error([&] { parse_score_form({{"task", "t"}, {"motion", "m"}, {"last_frame", png}}, limits); }).first, 400);
}

TEST(RankRequest, ParsesCandidatesAndRefusesTooMany) {
  RequestLimits limits;
  limits.max_candidates = 3;
  const std::string img = base64_encode(encoded(".png", 8, 8));
  json b = {{"task", "t"}, {"motion", "m"}, {"top", 2},
            {"candidates", {{{"name", "a"}, {"image", img}}, {{"trajectory", {{1, 1}}}, {"last_frame", img}}}}};
  const auto r = parse_rank_json(b.dump(), limits);
  ASSERT_EQ(r.candidates.size(), 2u);
  EXPECT_EQ(r.candidates[0].name, "a");
  EXPECT_EQ(r.candidates[1].name, "candidate-1");
  EXPECT_TRUE(r.candidates[1].is_trajectory);
  EXPECT_EQ(r.top, 2);
  b["candidates"] = json::array({{{"image", img}}, {{"image", img}}, {{"image", img}}, {{"image", img}}});
  EXPECT_EQ(api_error([&] { parse_rank_json(b.dump(), limits); }).first, 413);
  b["candidates"] = json::array({{{"image", img}}, {{"name", "x"}}});
  EXPECT_THAT(api_error([&] { parse_rank_json(b.dump(), limits); }).second, HasSubstr("'candidates[1].image' is missing"));
}

}  // namespace
}  // namespace motif::serve
