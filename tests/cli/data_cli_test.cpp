// `motif tokenize` and `motif preprocess` run as a user would, checked against the library and
// the preprocessing goldens.
#include <nlohmann/json.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "processor/tokenizer.h"
#include "tests/support/test_support.h"
#include "weights/safetensors.h"

namespace motif {
namespace {

using ::testing::ElementsAreArray;
using ::testing::HasSubstr;

std::string quote(const std::string& s) {
  return "'" + s + "'";
}

std::vector<int64_t> run_tokenize(const std::string& model,
                                  const std::string& text,
                                  const std::string& extra = "") {
  std::string out;
  const int rc = test::run_command(test::motif_binary() + " tokenize --tokenizer " + quote(model) +
                                       " --text " + quote(text) + extra,
                                   &out);
  EXPECT_EQ(rc, 0) << out;
  return nlohmann::json::parse(out).get<std::vector<int64_t>>();
}

TEST(CliData, TokenizePrintsLlavaIds) {
  const std::string model = test::fixture("hf-tiny/tokenizer/tokenizer.model");
  const auto tok = processor::Tokenizer::load(model);
  const std::string text = "USER: <image>\nIs the arm moving? ASSISTANT: 1</s>";
  const auto ids = run_tokenize(model, text);
  EXPECT_THAT(ids, ElementsAreArray(tok->encode_with_image(text)));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), processor::kImageTokenIndex), 1);
  EXPECT_EQ(ids.back(), 2);
  EXPECT_THAT(run_tokenize(model, text, " --image-token-id 512"),
              ElementsAreArray(tok->encode_with_image(text, 512)));
}

TEST(CliData, TokenizeMissingModelFails) {
  std::string out;
  const int rc = test::run_command(
      test::motif_binary() + " tokenize --tokenizer /nonexistent/tok.model --text hi", &out);
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("/nonexistent/tok.model"));
}

TEST(CliData, PreprocessWritesGoldenTensors) {
  const std::string out_path = test::temp_dir("cli") + "/pre.safetensors";
  std::string out;
  const int rc = test::run_command(test::motif_binary() + " preprocess --image " +
                                       test::fixture("hf-tiny/images/img1_portrait_48x80.png") +
                                       " --size 28 --out " + out_path,
                                   &out);
  ASSERT_EQ(rc, 0) << out;
  auto written = weights::SafetensorsFile::open(out_path);
  auto golden =
      weights::SafetensorsFile::open(test::fixture("hf-tiny/preprocess_golden.safetensors"));
  EXPECT_EQ(written->info("resized_u8").dtype, "U8");
  EXPECT_EQ(written->info("pixel_values").dtype, "F32");
  EXPECT_TRUE(test::all_close("resized_u8",
                              written->tensor("resized_u8"),
                              golden->tensor("img1_portrait_48x80.s28.resized_u8"),
                              0.0));
  EXPECT_TRUE(test::all_close("pixel_values",
                              written->tensor("pixel_values"),
                              golden->tensor("img1_portrait_48x80.s28.pixel_values"),
                              0.0));
}

TEST(CliData, PreprocessBadImageFails) {
  std::string out;
  const int rc = test::run_command(test::motif_binary() +
                                       " preprocess --image /nonexistent/x.png --size 28 --out " +
                                       test::temp_dir("cli") + "/x.safetensors",
                                   &out);
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(out, HasSubstr("/nonexistent/x.png"));
}

}  // namespace
}  // namespace motif
