// processor/tokenizer: the dlopen'ed SentencePiece shim beside torch, special-token splitting, LLaVA's
// tokenizer_image_token, against tests/fixtures/hf-tiny/tokenizer_golden.json (made with
// transformers 4.40 slow LlamaTokenizer, legacy=True, and haotian-liu/LLaVA mm_utils).
#include "processor/tokenizer.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "common/error.h"
#include "tests/processor/llama_tokenizer.h"
#include "tests/support/test_support.h"

namespace motif::processor {
namespace {

using ::testing::ElementsAreArray;
using ::testing::HasSubstr;

std::shared_ptr<Tokenizer> load_llama() { return test::load_llama_tokenizer(); }

nlohmann::json golden() {
  std::ifstream in(test::fixture("hf-tiny/tokenizer_golden.json"));
  return nlohmann::json::parse(in);
}

std::vector<int64_t> ids_of(const nlohmann::json& j) {
  return j.get<std::vector<int64_t>>();
}

// Checks every record of one tokenizer section of the golden file.
void check_golden_section(const Tokenizer& tok, const nlohmann::json& section) {
  const int64_t image_id = section.at("image_token_id").get<int64_t>();
  const int64_t pad_id = section.at("pad_token_id").get<int64_t>();
  ASSERT_EQ(tok.vocab_size(), section.at("vocab_size").get<int64_t>());
  ASSERT_EQ(tok.bos_id(), section.at("bos_token_id").get<int64_t>());
  ASSERT_EQ(tok.eos_id(), section.at("eos_token_id").get<int64_t>());
  const auto& prompts = section.at("prompts");
  ASSERT_EQ(prompts.size(), 12u);
  for (const auto& rec : prompts) {
    const std::string prompt = rec.at("prompt").get<std::string>();
    SCOPED_TRACE(rec.at("system").get<std::string>() + " / " + rec.at("kind").get<std::string>() +
                 " / " + rec.at("task").get<std::string>());
    const auto llava = tok.encode_with_image(prompt);
    EXPECT_THAT(llava, ElementsAreArray(ids_of(rec.at("original_llava_ids"))));
    EXPECT_THAT(tok.encode_with_image(prompt, image_id),
                ElementsAreArray(ids_of(rec.at("llava_hf_ids"))));
    const std::vector<AddedToken> added{{kImageToken, image_id}, {"<pad>", pad_id}};
    EXPECT_THAT(tok.encode(prompt, /*add_bos=*/true, added),
                ElementsAreArray(ids_of(rec.at("hf_slow_legacy_true"))));

    std::vector<std::string> pieces;
    for (int64_t id : llava)
      pieces.push_back(id == kImageTokenIndex ? kImageToken : tok.id_to_piece(id));
    EXPECT_THAT(pieces, ElementsAreArray(rec.at("pieces").get<std::vector<std::string>>()));
    if (rec.contains("answer_index")) {
      const auto at = rec.at("answer_index").get<size_t>();
      ASSERT_LT(at, llava.size());
      EXPECT_EQ(llava[at], rec.at("answer_token_id").get<int64_t>());
      EXPECT_EQ(llava[at], tok.piece_to_id(rec.at("answer").get<std::string>()));
    }
  }
}

TEST(Tokenizer, TinyGoldenRecords) {
  auto tok = Tokenizer::load(test::fixture("hf-tiny/tokenizer/tokenizer.model"));
  check_golden_section(*tok, golden().at("tokenizers").at("tiny_spm"));
}

TEST(Tokenizer, LlamaGoldenRecords) {
  auto tok = load_llama();
  ASSERT_TRUE(tok);
  check_golden_section(*tok, golden().at("tokenizers").at("llama_spm"));
}

// The STYLE.md 2.9 check: sentencepiece beside libtorch in one process, after torch has run.
TEST(Tokenizer, LlamaBesideTorch) {
  const auto t = torch::ones({2, 2}).sum();
  ASSERT_EQ(t.item<float>(), 4.0f);
  auto tok = load_llama();
  ASSERT_TRUE(tok);
  EXPECT_THAT(tok->encode("Hello, world!"), ElementsAreArray({1, 15043, 29892, 3186, 29991}));
  EXPECT_EQ(tok->piece_to_id("1"), 29896);
  EXPECT_EQ(tok->piece_to_id("0"), 29900);
  EXPECT_EQ(tok->piece_to_id("\xe2\x96\x81"), 29871);  // "▁"
  EXPECT_EQ(tok->id_to_piece(29871), "\xe2\x96\x81");
}

TEST(Tokenizer, EosTextBecomesEosId) {
  auto tok = load_llama();
  ASSERT_TRUE(tok);
  // Without splitting SentencePiece would give "▁</", "s", ">".
  // Spec 6.3: " ASSISTANT:" is ▁A SS IST ANT :, the answer " 1" is ▁ 1, then </s> = 2.
  EXPECT_THAT(tok->encode("ASSISTANT: 1</s>", /*add_bos=*/false),
              ElementsAreArray({319, 1799, 9047, 13566, 29901, 29871, 29896, 2}));
  EXPECT_NE(tok->encode_pieces_only("</s>"), std::vector<int64_t>{2});
}

TEST(Tokenizer, ImageTokenPlacement) {
  auto tok = Tokenizer::load(test::fixture("hf-tiny/tokenizer/tokenizer.model"));
  // Leading, doubled and trailing placeholders: one image id each, a single BOS.
  const auto ids = tok->encode_with_image("<image>a<image><image>", 7);
  const auto a = tok->encode("a", /*add_bos=*/false);
  std::vector<int64_t> expected{1, 7};
  expected.insert(expected.end(), a.begin(), a.end());
  expected.insert(expected.end(), {7, 7});
  EXPECT_THAT(ids, ElementsAreArray(expected));
  EXPECT_THAT(tok->encode_with_image("no image"), ElementsAreArray(tok->encode("no image")));
}

TEST(Tokenizer, MissingModelIsDataErrorNamingFile) {
  try {
    Tokenizer::load("/nonexistent/tokenizer.model");
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/tokenizer.model"));
    EXPECT_THAT(e.what(), HasSubstr("fetch_llama_tokenizer.sh"));
  }
}

TEST(Tokenizer, CorruptModelIsDataErrorNamingFile) {
  const std::string path = test::temp_dir("tok") + "/broken.model";
  std::ofstream(path) << "this is not a protobuf";
  try {
    Tokenizer::load(path);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("not a valid SentencePiece model"));
  }
}

TEST(Tokenizer, IdOutOfRangeIsDataError) {
  auto tok = Tokenizer::load(test::fixture("hf-tiny/tokenizer/tokenizer.model"));
  EXPECT_THROW(tok->id_to_piece(512), DataError);
  EXPECT_THROW(tok->id_to_piece(-1), DataError);
  EXPECT_EQ(tok->piece_to_id("definitely-not-a-piece"), tok->unk_id());
}

}  // namespace
}  // namespace motif::processor
