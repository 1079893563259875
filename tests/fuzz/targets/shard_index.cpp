// A Hugging Face shard index (model.safetensors.index.json): JSON, weight_map, bare shard names.
#include <string>

#include "common/error.h"
#include "tests/fuzz/fuzz_target.h"
#include "weights/shard_index.h"

MOTIF_FUZZ_TARGET(shard_index) {
  try {
    const auto index = motif::weights::parse_shard_index(
        std::string(reinterpret_cast<const char*>(data), size), "model.safetensors.index.json");
    for (const auto& file : index.shard_files) {
      // Accepted a name that leaves the index's folder.
      if (file.empty() || file == "." || file == ".." || file.find('/') != std::string::npos) __builtin_trap();
    }
  } catch (const motif::Error&) {
  }
  return 0;
}
