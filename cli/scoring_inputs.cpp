#include "cli/scoring_inputs.h"

namespace motif::cli {

std::shared_ptr<ScoringInputOptions> add_scoring_input_options(CLI::App* cmd) {
  auto o = std::make_shared<ScoringInputOptions>();
  cmd->add_option("--representation", o->representation,
                  "traj|raw|flow|storyboard-2|4|9 for demo folders (default: the run's shards', else traj)");
  cmd->add_option("--image-size", o->image_size,
                  "side inputs are resized to (default: the run's shards' --image-size, else the model's)");
  cmd->add_option("--batch-size", o->batch_size, "pairs per forward pass (score: motions per shared-prefix group)")->capture_default_str();
  return o;
}

}  // namespace motif::cli
