// motif score --run RUN | --model M --adapter A  (--image FILE | --demo FOLDER) --task T
//             --motion M [--motion M ...] [--representation R] [--threshold T] [--json]
//             [--no-shared-prefix]
// P(1), logit("1") - logit("0") and the decision for each motion description of one input.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "cli/detector_options.h"
#include "cli/scoring_inputs.h"
#include "common/error.h"
#include "common/log.h"
#include "eval/detector.h"
#include "eval/metrics.h"
#include "eval/report.h"

namespace motif::cli {
namespace {

struct ScoreOptions {
  std::string image, demo, task;
  std::vector<std::string> motions;
  double threshold = 0.5;
  bool json = false;
  bool shared_prefix = true;
};

}  // namespace

Action register_score(CLI::App& app) {
  auto* cmd = app.add_subcommand("score", "P(1) of one image or demo folder for each motion description");
  auto det = add_detector_options(cmd);
  auto in = add_scoring_input_options(cmd);
  auto o = std::make_shared<ScoreOptions>();
  auto* image = cmd->add_option("--image", o->image, "an image file (a rendered motion representation)");
  auto* demo = cmd->add_option("--demo", o->demo, "a demo folder (frames/ or video.mp4, last.png, trajectory)");
  image->excludes(demo);
  cmd->add_option("--task", o->task, "task instruction, e.g. \"shake the bottle\"")->required();
  cmd->add_option("--motion", o->motions, "motion description (repeat for several)")->required();
  auto* threshold = cmd->add_option("--threshold", o->threshold, "decide 1 when P(1) >= T (default: argmax)");
  cmd->add_flag("--json", o->json, "print JSON instead of a table");
  cmd->add_flag("--shared-prefix,!--no-shared-prefix", o->shared_prefix,
                "run the image and prompt prefix once for all motions (default; same scores within 1e-5)");
  return [det, in, o, threshold] {
    if (o->image.empty() && o->demo.empty()) throw ConfigError("score: give --image FILE or --demo FOLDER");
    if (threshold->count() > 0 && !(o->threshold >= 0.0 && o->threshold <= 1.0)) {
      throw ConfigError(fmt::format("score: --threshold {} outside [0, 1]", o->threshold));
    }
    const auto rule = threshold->count() > 0 ? eval::DecisionRule::threshold(o->threshold)
                                             : eval::DecisionRule::argmax();
    // Before any weights load: the input exists.
    if (!o->image.empty() && !std::filesystem::is_regular_file(o->image)) {
      throw DataError(fmt::format("image '{}' does not exist or is not a file", o->image));
    }
    if (!o->demo.empty() && !std::filesystem::is_directory(o->demo)) {
      throw DataError(fmt::format("demo folder '{}' does not exist or is not a folder", o->demo));
    }
    auto session = open_detector(*det);
    InputRenderer renderer(resolve_scoring_inputs(session, *in));
    const bool is_demo = !o->demo.empty();
    const cv::Mat img = is_demo ? renderer.demo_folder(o->demo) : renderer.image_file(o->image);
    log_info("score: {} {} ({}), {} motion(s)", is_demo ? "demo" : "image", is_demo ? o->demo : o->image,
             is_demo ? renderer.inputs().origin : fmt::format("{} px", renderer.inputs().image_size),
             o->motions.size());

    std::vector<train::Example> examples;
    for (const auto& m : o->motions) {
      train::Example ex;
      ex.image = img;
      ex.task = o->task;
      ex.motion = m;
      ex.demo_id = is_demo ? o->demo : o->image;  // one image: one group
      examples.push_back(std::move(ex));
    }
    const auto scored =
        eval::score_examples(session.model, *session.builder, examples, in->batch_size, {}, o->shared_prefix);

    if (o->json) {
      nlohmann::json results = nlohmann::json::array();
      for (size_t i = 0; i < scored.size(); ++i) {
        results.push_back({{"motion", o->motions[i]},
                           {"p1", scored[i].p1},
                           {"logit_diff", scored[i].logit_diff},
                           {"decision", rule.decide(scored[i].p1)}});
      }
      nlohmann::json j = {{"input", is_demo ? o->demo : o->image},
                          {"input_kind", is_demo ? "demo" : "image"},
                          {"representation", is_demo ? nlohmann::json(renderer.inputs().representation.name())
                                                     : nlohmann::json(nullptr)},
                          {"image_size", renderer.inputs().image_size},
                          {"task", o->task},
                          {"decision_rule", rule.describe()},
                          {"threshold", rule.is_argmax() ? nlohmann::json(nullptr) : nlohmann::json(rule.value())},
                          {"results", results}};
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::string out;
    out += fmt::format("input: {} {}", is_demo ? "demo" : "image", is_demo ? o->demo : o->image);
    out += is_demo ? fmt::format(" ({})\n", renderer.inputs().origin)
                   : fmt::format(" ({} px)\n", renderer.inputs().image_size);
    out += fmt::format("task: {}\ndecision: {}\n\n", o->task, rule.describe());
    out += "| motion | P(1) | logit diff | decision |\n|---|---:|---:|---:|\n";
    for (size_t i = 0; i < scored.size(); ++i) {
      out += fmt::format("| {} | {:.4f} | {:+.3f} | {} |\n", eval::markdown_cell(o->motions[i]), scored[i].p1, scored[i].logit_diff,
                         rule.decide(scored[i].p1));
    }
    std::printf("%s", out.c_str());
  };
}

}  // namespace motif::cli
