// motif synth --out DIR --human N --robot M --seed S: a complete synthetic MotIF-like dataset.
#include <memory>

#include "cli/commands.h"
#include "data/synth.h"

namespace motif::cli {

Action register_synth(CLI::App& app) {
  auto* cmd = app.add_subcommand("synth", "generate a synthetic MotIF-like dataset (offline, seeded)");
  auto o = std::make_shared<data::SynthOptions>();
  cmd->add_option("--out", o->out, "output folder (manifest.json, synth.json, demos/)")->required();
  cmd->add_option("--human", o->human, "number of human demos")->capture_default_str();
  cmd->add_option("--robot", o->robot, "number of robot demos")->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
  cmd->add_option("--frame-size", o->frame_size, "frame side in pixels")->capture_default_str();
  cmd->add_option("--frames", o->frames, "frames per demo")->capture_default_str();
  cmd->add_option("--video-format", o->video_format, "frames (PNG folder) or mp4")
      ->capture_default_str();
  cmd->add_option("--layout", o->layout,
                  "manifest (manifest.json + demos/) or motif1k (a tree shaped like the MotIF-1K release)")
      ->capture_default_str();
  add_force_flag(cmd, o->force);
  return [o] { data::synthesize(*o); };
}

}  // namespace motif::cli
