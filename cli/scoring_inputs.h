// What `motif score` and `motif rank` feed a trained detector: an image file (already a motion
// representation) or a demo folder (data/demo_folder.h) rendered with the chosen representation by
// the same code as build-shards and render. Either way the image ends up S x S through LLaVA's
// Pillow-exact preprocessing (processor::preprocess_u8), S = the shards' --image-size, exactly as a
// shard image is made; the batch builder then brings it to the model's size like in training.
#pragma once

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <memory>
#include <string>

#include "data/demo_folder.h"
#include "data/representation.h"
#include "train/session.h"

namespace motif::cli {

struct ScoringInputOptions {
  std::string representation;  // empty: the run's shards' (index.json), else traj
  int image_size = 0;          // 0: the run's shards' --image-size, else the model's image size
  int64_t batch_size = 16;
};

std::shared_ptr<ScoringInputOptions> add_scoring_input_options(CLI::App* cmd);

struct ScoringInputs {
  data::Representation representation;
  int image_size = 0;
  std::string origin;  // where the representation and size came from, for the log and --json
};

// Resolves the defaults above from the session (its data.shards/index.json when it exists).
ScoringInputs resolve_scoring_inputs(const train::Session& session, const ScoringInputOptions& options);

class InputRenderer {
 public:
  explicit InputRenderer(ScoringInputs inputs) : inputs_(std::move(inputs)) {}
  const ScoringInputs& inputs() const { return inputs_; }

  // Any RGB/grey image file -> S x S RGB uint8. DataError naming the file when missing/undecodable.
  cv::Mat image_file(const std::string& path) const;
  // A demo folder rendered with the representation -> S x S RGB uint8. DataError naming the
  // folder and the missing item when it lacks what the representation needs.
  cv::Mat demo_folder(const std::string& dir);

 private:
  ScoringInputs inputs_;
  data::DemoFolderLoader loader_;
};

// True for .png/.jpg/.jpeg/.bmp/.webp/.tif/.tiff (case-insensitive): what rank takes as images.
bool has_image_extension(const std::string& path);

}  // namespace motif::cli
