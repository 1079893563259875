// A Hugging Face shard index (model.safetensors.index.json, pytorch_model.bin.index.json), parsed
// and checked without LibTorch: the tensor sources (tensor_source.h) and the fuzz target share it.
//   {"metadata": {...}, "weight_map": {"<tensor name>": "<shard file name>", ...}}
// A shard lies beside its index: each entry must be a bare file name, so an index can never make
// the loader open (or echo) anything else.
#pragma once

#include <string>
#include <vector>

namespace motif::weights {

struct ShardIndex {
  std::vector<std::string> shard_files;  // bare file names, each once, in order of first mention
  size_t tensors = 0;                    // weight_map entries
};

// `text` is the index file's content; `path` names it in errors (WeightError).
ShardIndex parse_shard_index(const std::string& text, const std::string& path);

}  // namespace motif::weights
