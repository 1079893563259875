// `motif build-shards`: manifests -> representation images -> pairs -> HDF5 shards.
//
// Output folder (common/output_policy.h: built in a temporary sibling and swapped in; an existing
// folder is replaced only when it is a shard folder motif wrote, or with --force):
//   <split>-NNNNN.h5   shards of at most demos_per_shard demos each, one split per shard
//   index.json         schema version, representation, options, shards with counts, skipped demos
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "common/output_policy.h"
#include "data/frame_embedding.h"
#include "data/manifest.h"
#include "data/split_rules.h"
#include "data/text_similarity.h"

namespace motif::data {

// Where a demo's negatives come from: the descriptions of its own split, or of every split.
enum class NegativePoolScope { kSplit, kAll };
inline constexpr EnumName<NegativePoolScope> kNegativePoolScopes[] = {{"split", NegativePoolScope::kSplit},
                                                                    {"all", NegativePoolScope::kAll}};

struct BuildShardsOptions {
  std::vector<std::string> manifests;
  std::string root;
  std::string out;
  std::string representation = "traj";
  int negatives = 10;
  int image_size = 336;
  int demos_per_shard = 256;
  NegativePoolScope negative_pool = NegativePoolScope::kSplit;
  bool strict = false;                  // unreadable demos are errors instead of skipped
  bool force = false;                   // replace an --out that is not a motif shard folder
  int max_video_frames = 64;
  ManifestDefaults defaults;            // for MotIF-1K files
  SplitRules splits;                    // data/split_rules.h (--split-file, --split-from, fractions)
  // Optional model-based embeddings (data/model_embedders.h, `--embed-model`): storyboard
  // keyframes from the frozen CLIP tower instead of the pixel embedding, and negatives ranked by
  // mean-pooled LLM token embeddings instead of TF-IDF. Empty: the documented defaults.
  FrameEmbedder frame_embedder;
  std::function<TextEmbeddings(const std::vector<std::string>&)> text_embedder;
};

struct BuildShardsSummary {
  int demos = 0, skipped = 0, shards = 0;
  int64_t pairs = 0;
  double seconds = 0.0;
};

BuildShardsSummary build_shards(const BuildShardsOptions& options);

// The shard folder `out` as an output of the policy (common/output_policy.h), checked: ConfigError
// when it may not be replaced. `inputs` are the command's own files and folders.
OutputTarget shard_output(const std::string& out, bool force, const std::vector<std::string>& inputs);

// Sorted *.h5 files of a shard folder; DataError when the folder is missing or has none.
std::vector<std::string> list_shards(const std::string& dir);

}  // namespace motif::data
