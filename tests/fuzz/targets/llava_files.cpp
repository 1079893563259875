// LLaVA conversation JSON and model_vqa question/answer JSONL (MotIF-1K's release files).
#include "common/error.h"
#include "data/llava_files.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(llava_files) {
  const auto path = motif::fuzz::input_file(data, size, "conversations.json");
  motif::data::LlavaReadOptions options;
  options.image_folder = "/nonexistent-images";
  for (const bool strict : {false, true}) {
    options.strict = strict;
    try {
      (void)motif::data::read_llava_conversations(path, options, [](motif::data::LabeledQuestion&&) {});
    } catch (const motif::Error&) {
    }
    try {
      (void)motif::data::read_vqa_questions(path, path, options, [](motif::data::LabeledQuestion&&) {});
    } catch (const motif::Error&) {
    }
  }
  return 0;
}
