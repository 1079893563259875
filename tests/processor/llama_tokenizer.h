// Paths the data tests need beyond tests/fixtures: the real LLaMA tokenizer, which is git-ignored
// and fetched by scripts/fetch_llama_tokenizer.sh (a missing file is a failure, never a skip).
#pragma once

#include <filesystem>
#include <string>

#include "processor/tokenizer.h"
#include "tests/support/test_support.h"

namespace motif::test {

// <repo>/checkpoints/llama-tokenizer/tokenizer.model (tests/fixtures/README.md is two levels down).
inline std::string llama_tokenizer_path() {
  namespace fs = std::filesystem;
  const fs::path repo = fs::path(fixture("README.md")).parent_path().parent_path().parent_path();
  return (repo / "checkpoints" / "llama-tokenizer" / "tokenizer.model").string();
}

inline const char* kFetchTokenizerHint =
    "---> HINT: run scripts/fetch_llama_tokenizer.sh to fetch the LLaMA tokenizer";

// The real tokenizer, or nullptr after recording a test failure with the fetch hint.
inline std::shared_ptr<processor::Tokenizer> load_llama_tokenizer() {
  const std::string path = llama_tokenizer_path();
  if (!std::filesystem::exists(path)) {
    ADD_FAILURE() << "missing real tokenizer " << path << "\n" << kFetchTokenizerHint;
    return nullptr;
  }
  return processor::Tokenizer::load(path);
}

}  // namespace motif::test
