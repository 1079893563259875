// A read-only set of named tensors backed by checkpoint files: one .safetensors, one torch.save
// .bin (pickle zip), a folder of shards with model.safetensors.index.json or
// pytorch_model.bin.index.json, or several of these combined (LLaVA + a separate CLIP).
#pragma once

#include <ATen/core/Tensor.h>

#include <memory>
#include <string>
#include <vector>

namespace motif::weights {

class TensorSource {
 public:
  virtual ~TensorSource() = default;
  virtual std::vector<std::string> names() const = 0;
  virtual bool contains(const std::string& name) const = 0;
  virtual std::vector<int64_t> shape(const std::string& name) const = 0;
  virtual std::string dtype(const std::string& name) const = 0;  // safetensors spelling
  // safetensors: zero-copy view over the mmap; .bin: a tensor of the loaded pickle.
  virtual at::Tensor get(const std::string& name) const = 0;
  // The file a tensor comes from, for error messages.
  virtual std::string origin(const std::string& name) const = 0;
  // What was opened (for messages and `motif inspect`).
  virtual std::string description() const = 0;
};

// Opens a file or folder; throws WeightError naming the path when nothing loadable is found.
std::shared_ptr<TensorSource> open_tensor_source(const std::string& path);

// Union of several sources; a name present in two sources is an error naming both files.
std::shared_ptr<TensorSource> combine_sources(std::vector<std::shared_ptr<TensorSource>> sources);

}  // namespace motif::weights
