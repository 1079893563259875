// LLaMA SentencePiece tokenizer with the two behaviours LLaVA-1.5 training relies on:
//  * special tokens (<unk>, <s>, </s>, plus any added tokens) are split out of the text before
//    SentencePiece sees it, as transformers' slow LlamaTokenizer(legacy=True) does (v4.40,
//    tokenization_utils.py `tokenize` + tokenization_llama.py), so "1</s>" -> [29896, 2];
//  * `<image>` handling of haotian-liu/LLaVA llava/mm_utils.py `tokenizer_image_token`.
// SentencePiece itself lives in the dlopen'ed shim processor/spm_shim.cpp (see spm_shim_api.h).
//
// Usage:
//   auto tok = motif::processor::Tokenizer::load("checkpoints/llama-tokenizer/tokenizer.model");
//   std::vector<int64_t> ids = tok->encode_with_image("USER: <image>\nHi");  // -200 for <image>
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace motif::processor {

// LLaVA's IMAGE_TOKEN_INDEX (llava/constants.py): the placeholder id for one image.
constexpr int64_t kImageTokenIndex = -200;
constexpr const char* kImageToken = "<image>";

// A token matched literally in the text and given a fixed id (HF "added token").
struct AddedToken {
  std::string text;
  int64_t id = 0;
};

struct SpmHandle;  // the shim's functions plus one loaded model

class Tokenizer {
 public:
  // Loads a SentencePiece tokenizer.model through the shim. Throws DataError naming the file when
  // it is missing or not a valid model, Error when the shim library cannot be opened.
  static std::shared_ptr<Tokenizer> load(const std::string& model_path);
  ~Tokenizer();
  Tokenizer(const Tokenizer&) = delete;
  Tokenizer& operator=(const Tokenizer&) = delete;

  // HF slow LlamaTokenizer(legacy=True)(text).input_ids: the special tokens and `added` split out,
  // every other segment encoded by SentencePiece separately; BOS first when add_bos.
  std::vector<int64_t> encode(const std::string& text,
                              bool add_bos = true,
                              const std::vector<AddedToken>& added = {}) const;

  // LLaVA tokenizer_image_token: split on "<image>", encode each chunk with BOS, keep only the
  // first chunk's BOS, put one image_token_id between chunks.
  std::vector<int64_t> encode_with_image(const std::string& text,
                                         int64_t image_token_id = kImageTokenIndex) const;

  // SentencePiece only: no special-token splitting, no BOS.
  std::vector<int64_t> encode_pieces_only(std::string_view text) const;

  std::string id_to_piece(int64_t id) const;            // throws DataError when out of range
  int64_t piece_to_id(const std::string& piece) const;  // unk_id() when not in the vocabulary

  int64_t bos_id() const { return bos_id_; }

  int64_t eos_id() const { return eos_id_; }

  int64_t unk_id() const { return unk_id_; }

  int64_t vocab_size() const { return vocab_size_; }

  const std::string& path() const { return path_; }

 private:
  Tokenizer() = default;
  std::string path_;
  std::unique_ptr<SpmHandle> spm_;
  int64_t bos_id_ = -1;
  int64_t eos_id_ = -1;
  int64_t unk_id_ = -1;
  int64_t vocab_size_ = 0;
};

}  // namespace motif::processor
