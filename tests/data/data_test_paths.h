// Paths the data tests need beyond tests/fixtures: the real LLaMA tokenizer, which is git-ignored
// and fetched by scripts/fetch_llama_tokenizer.sh (a missing file is a failure, never a skip).
#pragma once

#include <filesystem>
#include <string>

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

}  // namespace motif::test
