// The command-line side of what `motif score` and `motif rank` feed a trained detector
// (eval/scoring_inputs.h): the representation, the image size and the batch size.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "eval/scoring_inputs.h"

namespace motif::cli {

using eval::InputRenderer;
using eval::ScoringInputs;
using eval::has_image_extension;

struct ScoringInputOptions {
  std::string representation;  // empty: the run's shards' (index.json), else traj
  int image_size = 0;          // 0: the run's shards' --image-size, else the model's image size
  int64_t batch_size = 16;
};

std::shared_ptr<ScoringInputOptions> add_scoring_input_options(CLI::App* cmd);

inline ScoringInputs resolve_scoring_inputs(const train::Session& session, const ScoringInputOptions& options) {
  return eval::resolve_scoring_inputs(session, options.representation, options.image_size);
}

}  // namespace motif::cli
