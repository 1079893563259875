// `motif build-shards --llava-json FILE...`: LLaVA conversation JSONs (the MotIF-1K release's
// training files, data/llava_files.h) into shards, as they are. Their images are the
// representation, pre-rendered: each is padded to a square with LLaVA's mean colour and resized
// (as LLaVA's image_aspect_ratio "pad" does), and the entries that share an image become that
// image's group of pairs with the labels the file gives (no negatives are mined).
//
//   representation  --representation, else inferred from the image folders the release uses:
//                   last_frame_trajviz -> traj, last_frame_raw -> raw, opticalflow -> flow,
//                   storyboard_keyN[_trajviz] -> storyboard-N; images of one run must agree.
//   agent, demo id  data/llava_files.h agent_of_image / demo_id_of_image; --agent overrides.
//   category        --category, else the task instruction's keywords (as for MotIF-1K files).
//   split           --split (default train) for every image.
#pragma once

#include <string>
#include <vector>

#include "data/build_shards.h"
#include "data/llava_files.h"

namespace motif::data {

struct LlavaShardsOptions {
  std::vector<std::string> files;  // LLaVA conversation JSONs
  std::string image_folder;        // LLaVA's --image_folder (default: each file's folder)
  std::string out;
  std::string representation;      // empty: inferred from the image folders
  int image_size = 336;
  int demos_per_shard = 256;
  ManifestDefaults defaults;       // --agent, --category, --split
  processor::QuestionTemplate question = processor::QuestionTemplate::kMotif;
  bool strict = false;             // unusable entries or unreadable images are errors
  bool force = false;              // replace an --out that is not a motif shard folder
};

BuildShardsSummary build_shards_from_llava(const LlavaShardsOptions& options);

// The representation a release folder holds ("" when the path names none of them).
std::string representation_of_release_folder(const std::string& image);

}  // namespace motif::data
