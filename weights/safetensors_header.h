// The safetensors header (format: huggingface/safetensors README, "Format"), parsed and checked
// without LibTorch: the reader (safetensors.h) and the fuzz target (tests/fuzz) share it.
//   bytes 0..7   u64 little-endian header length N (at most 100 MB, as the reference reader)
//   bytes 8..8+N JSON {name: {dtype, shape, data_offsets:[begin,end]}, "__metadata__": {str: str}}
//   rest         data buffer; offsets are relative to it and must tile it exactly
// Element and byte counts are checked for 64-bit overflow; duplicate names are errors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace motif::weights {

struct TensorInfo {
  std::string name;
  std::string dtype;  // safetensors spelling: F32, BF16, I64, ...
  std::vector<int64_t> shape;
  uint64_t begin = 0;  // relative to the data buffer
  uint64_t end = 0;
};

struct SafetensorsHeader {
  uint64_t data_start = 0;  // 8 + N
  std::map<std::string, TensorInfo> tensors;
  std::map<std::string, std::string> metadata;
};

// `bytes` holds the whole file of `file_size` bytes (or at least its first 8 + N). Throws
// WeightError naming `path` and the tensor on any problem.
SafetensorsHeader parse_safetensors_header(const uint8_t* bytes, uint64_t file_size, const std::string& path);

// Bytes per element for a safetensors dtype string; throws for unknown dtypes.
size_t dtype_size(const std::string& dtype);

}  // namespace motif::weights
