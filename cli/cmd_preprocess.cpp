// motif preprocess --image FILE --size S --out OUT.safetensors: LLaVA-1.5 "pad" preprocessing of
// one image; writes resized_u8 [S, S, 3] U8 (what CLIPImageProcessor rescales) and
// pixel_values [3, S, S] F32 (the vision tower input).
#include <memory>
#include <string>

#include "cli/commands.h"
#include "common/output_policy.h"
#include "common/log.h"
#include "processor/image_preprocess.h"
#include "processor/pixel_values.h"
#include "weights/safetensors.h"

namespace motif::cli {

Action register_preprocess(CLI::App& app) {
  auto* cmd = app.add_subcommand("preprocess", "LLaVA-1.5 image preprocessing to safetensors");

  struct Options {
    std::string image;
    int size = 336;
    std::string out;
  };

  auto opt = std::make_shared<Options>();
  cmd->add_option("--image", opt->image, "input image (png, jpg, ...)")->required();
  cmd->add_option("--size", opt->size, "output side S (336 for CLIP ViT-L/14-336)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--out", opt->out, "output .safetensors")->required();
  return [opt] {
    check_output_file(opt->out, {opt->image});
    const cv::Mat u8 = processor::preprocess_u8(processor::load_rgb(opt->image), opt->size);  // (S, S, 3)
    weights::write_safetensors(
        opt->out,
        {{"resized_u8", processor::mat_to_u8_tensor(u8)}, {"pixel_values", processor::pixel_values(u8)}},
        {{"source", opt->image}, {"size", std::to_string(opt->size)}});
    log_info("preprocess: {} -> {} ({}x{})", opt->image, opt->out, opt->size, opt->size);
  };
}

}  // namespace motif::cli
