// What a trained detector is fed by `motif score`, `motif rank` and `motif serve`: an image file or
// upload (already a motion representation), a demo folder, or an uploaded last frame with its
// trajectory — the last two rendered with the chosen representation by the same code as
// build-shards and render. Either way the image ends up S x S through LLaVA's Pillow-exact
// preprocessing (processor::preprocess_u8), S = the shards' --image-size, exactly as a shard image
// is made; the batch builder then brings it to the model's size like in training.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "data/demo_folder.h"
#include "data/representation.h"
#include "train/session.h"

namespace motif::eval {

struct ScoringInputs {
  data::Representation representation;
  int image_size = 0;
  std::string origin;  // where the representation and size came from, for the log and --json
};

// `representation` empty: the run's shards' (data.shards/index.json), else traj; `image_size` 0:
// the run's shards' --image-size, else the model's image size.
ScoringInputs resolve_scoring_inputs(const train::Session& session, const std::string& representation, int image_size);

class InputRenderer {
 public:
  explicit InputRenderer(ScoringInputs inputs) : inputs_(std::move(inputs)) {}
  const ScoringInputs& inputs() const { return inputs_; }

  // Any RGB/grey image file -> S x S RGB uint8. DataError naming the file when missing/undecodable.
  cv::Mat image_file(const std::string& path) const;
  // The same for encoded bytes in memory (an upload); `label` names them in errors.
  cv::Mat image_bytes(const std::string& bytes, const std::string& label) const;
  // A demo folder rendered with the representation -> S x S RGB uint8. DataError naming the
  // folder and the missing item when it lacks what the representation needs.
  cv::Mat demo_folder(const std::string& dir);
  // An encoded last frame and its trajectory rendered as a demo folder with that last.png and
  // trajectory.json would be (traj, raw; the video representations are a DataError).
  cv::Mat last_frame_bytes(const std::string& bytes, const std::vector<data::Point2>& trajectory,
                           const std::string& label) const;

 private:
  ScoringInputs inputs_;
  data::DemoFolderLoader loader_;
};

// True for .png/.jpg/.jpeg/.bmp/.webp/.tif/.tiff (case-insensitive): what rank takes as images.
bool has_image_extension(const std::string& path);

}  // namespace motif::eval
