// motif tokenize --tokenizer FILE --text STRING [--image-token-id N]: the ids of LLaVA's
// tokenizer_image_token (<image> -> -200 unless an id is given; "</s>" -> EOS) as a JSON array.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.h"
#include "processor/tokenizer.h"

namespace motif::cli {

Action register_tokenize(CLI::App& app) {
  auto* cmd = app.add_subcommand("tokenize", "print the LLaVA token ids of a text as JSON");

  struct Options {
    std::string tokenizer;
    std::string text;
    int64_t image_token_id = processor::kImageTokenIndex;
  };

  auto opt = std::make_shared<Options>();
  cmd->add_option("--tokenizer", opt->tokenizer, "SentencePiece tokenizer.model")->required();
  cmd->add_option("--text", opt->text, "text; each <image> becomes one image id")->required();
  cmd->add_option("--image-token-id",
                  opt->image_token_id,
                  "id for <image> (default -200, LLaVA's IMAGE_TOKEN_INDEX)");
  return [opt] {
    const auto tok = processor::Tokenizer::load(opt->tokenizer);
    const auto ids = tok->encode_with_image(opt->text, opt->image_token_id);
    std::printf("[%s]\n", fmt::format("{}", fmt::join(ids, ", ")).c_str());
  };
}

}  // namespace motif::cli
