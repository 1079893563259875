// Manifests: ours (JSON list or JSONL) and MotIF-1K's *_motion_data_info.json, with paths resolved
// under a root.
#include "common/error.h"
#include "data/manifest.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(manifest) {
  const auto path = motif::fuzz::input_file(data, size, "stretch_motion_data_info.json");
  for (const bool motif1k : {false, true}) {
    try {
      const auto demos = motif1k ? motif::data::load_any_manifest(path, "/nonexistent-root", {})
                                 : motif::data::load_manifest(path, "/nonexistent-root");
      motif::data::check_unique_ids(demos);
    } catch (const motif::Error&) {
    }
  }
  return 0;
}
