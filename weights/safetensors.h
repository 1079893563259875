// safetensors reader and writer (format: huggingface/safetensors README, "Format").
//   bytes 0..7   u64 little-endian header length N
//   bytes 8..8+N JSON {name: {dtype, shape, data_offsets:[begin,end]}, "__metadata__": {str: str}}
//   rest         data buffer; offsets are relative to it, must tile it exactly (no holes/overlaps)
// Files are mmap'd (copy-on-write) and tensors are zero-copy views that keep the mapping alive.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "weights/safetensors_header.h"

namespace motif::weights {


class SafetensorsFile {
 public:
  // Opens and validates; throws WeightError naming the file (and tensor) on any problem.
  static std::shared_ptr<SafetensorsFile> open(const std::string& path);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  const std::map<std::string, TensorInfo>& tensors() const { return tensors_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  bool contains(const std::string& name) const { return tensors_.count(name) != 0; }
  const TensorInfo& info(const std::string& name) const;

  // Zero-copy view over the mapping (writes are private to this process).
  at::Tensor tensor(const std::string& name) const;

 private:
  SafetensorsFile() = default;
  std::string path_;
  void* map_ = nullptr;
  size_t map_size_ = 0;
  uint64_t data_start_ = 0;
  std::map<std::string, TensorInfo> tensors_;
  std::map<std::string, std::string> metadata_;
  std::weak_ptr<SafetensorsFile> self_;
};

std::string dtype_name(c10::ScalarType type);
c10::ScalarType dtype_to_scalar(const std::string& dtype, const std::string& where);

// What a streamed file will hold: the header is written from these before any data.
struct TensorSpec {
  std::string name;
  c10::ScalarType dtype;
  std::vector<int64_t> shape;
};

// Writes the tensors of `specs` in the reference writer's order (descending alignment, then name),
// asking produce(spec) for each in turn and dropping it once written, so memory holds one tensor
// at a time (motif init writes 7B models this way). Header padded with spaces to a multiple of 8;
// __metadata__ always has format=pt. Written to a temporary name and renamed, so `path` is either
// old or complete. A produced tensor of another dtype or shape than its spec is a WeightError.
// written(spec), when given, is called once a tensor's bytes are handed to the file.
void write_safetensors_streaming(const std::string& path, std::vector<TensorSpec> specs,
                                 const std::function<at::Tensor(const TensorSpec&)>& produce,
                                 std::map<std::string, std::string> metadata = {},
                                 const std::function<void(const TensorSpec&)>& written = nullptr);

// Bytes of a spec's data: element size × every dimension.
uint64_t tensor_bytes(const TensorSpec& spec);

// The same for tensors in memory (made contiguous, CPU).
void write_safetensors(const std::string& path,
                       const std::vector<std::pair<std::string, at::Tensor>>& tensors,
                       std::map<std::string, std::string> metadata = {});

}  // namespace motif::weights
