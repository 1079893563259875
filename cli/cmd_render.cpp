// motif render --manifest FILE --root DIR --demo ID --representation R --out PNG [--image-size N]
// Renders one demo's representation to a PNG (--image-size 0: source resolution, no resize).
#include <memory>

#include "cli/commands.h"
#include "common/error.h"
#include "common/output_policy.h"
#include "data/manifest.h"
#include "data/representation.h"
#include "data/video_frames.h"

namespace motif::cli {

Action register_render(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "render one demo's motion representation to a PNG");
  struct Opts {
    std::string manifest, root, demo, representation = "traj", out;
    int image_size = 336;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--manifest", o->manifest, "manifest file")->required();
  cmd->add_option("--root", o->root, "folder the manifest paths are relative to")->required();
  cmd->add_option("--demo", o->demo, "demo id")->required();
  cmd->add_option("--representation", o->representation, "representation")->capture_default_str();
  cmd->add_option("--out", o->out, "output PNG")->required();
  cmd->add_option("--image-size", o->image_size, "output side (0: source resolution)")
      ->capture_default_str();
  add_follow_symlinks_flag(cmd);
  return [o] {
    check_output_file(o->out, {o->manifest});
    const auto demos = data::load_any_manifest(o->manifest, o->root, {});
    const auto rep = data::Representation::parse(o->representation);
    for (const auto& d : demos) {
      if (d.id != o->demo) continue;
      data::RenderOptions ro;
      ro.image_size = o->image_size;
      const cv::Mat img = o->image_size > 0 ? data::render_representation(d, rep, ro)
                                            : data::render_source(d, rep, ro);
      data::write_rgb_image(o->out, img);
      return;
    }
    throw ConfigError(fmt::format("render: no demo '{}' in {}", o->demo, o->manifest));
  };
}

}  // namespace motif::cli
