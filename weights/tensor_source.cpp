#include "weights/tensor_source.h"

#include <torch/serialize.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/strings.h"
#include "weights/safetensors.h"
#include "weights/shard_index.h"

namespace motif::weights {
namespace fs = std::filesystem;
namespace {

// One tensor's home: a safetensors file or an in-memory pickle dict.
struct Entry {
  std::shared_ptr<SafetensorsFile> st;  // set for safetensors
  at::Tensor loaded;                    // set for .bin
  std::string file;
};

class FileSetSource : public TensorSource {
 public:
  explicit FileSetSource(std::string description) : description_(std::move(description)) {}

  void add_safetensors(const std::string& path) {
    auto f = SafetensorsFile::open(path);
    for (const auto& [name, info] : f->tensors()) add(name, Entry{f, {}, path});
  }

  void add_pickle(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw WeightError(fmt::format("{}: cannot open", path));
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    c10::IValue value;
    try {
      value = torch::pickle_load(bytes);
    } catch (const std::exception& e) {
      throw WeightError(fmt::format("{}: not a readable torch.save file ({})", path,
                                    first_line(e.what())));
    }
    if (!value.isGenericDict()) {
      throw WeightError(fmt::format("{}: expected a dict of tensors (a state_dict), got {}", path,
                                    value.tagKind()));
    }
    for (const auto& item : value.toGenericDict()) {
      if (!item.key().isString() || !item.value().isTensor()) {
        throw WeightError(fmt::format("{}: state_dict entries must be name → tensor", path));
      }
      add(item.key().toStringRef(), Entry{nullptr, item.value().toTensor(), path});
    }
  }

  std::vector<std::string> names() const override {
    std::vector<std::string> out;
    out.reserve(entries_.size());
    for (const auto& [name, e] : entries_) out.push_back(name);
    return out;
  }
  bool contains(const std::string& name) const override { return entries_.count(name) != 0; }
  std::vector<int64_t> shape(const std::string& name) const override {
    const auto& e = entry(name);
    return e.st ? e.st->info(name).shape : e.loaded.sizes().vec();
  }
  std::string dtype(const std::string& name) const override {
    const auto& e = entry(name);
    return e.st ? e.st->info(name).dtype : dtype_name(e.loaded.scalar_type());
  }
  at::Tensor get(const std::string& name) const override {
    const auto& e = entry(name);
    return e.st ? e.st->tensor(name) : e.loaded;
  }
  std::string origin(const std::string& name) const override { return entry(name).file; }
  std::string description() const override { return description_; }
  size_t size() const { return entries_.size(); }

 private:
  void add(const std::string& name, Entry e) {
    auto [it, inserted] = entries_.emplace(name, e);
    if (!inserted) {
      throw WeightError(fmt::format("tensor \"{}\" appears in both {} and {}", name, it->second.file,
                                    e.file));
    }
  }
  const Entry& entry(const std::string& name) const {
    auto it = entries_.find(name);
    if (it == entries_.end()) throw WeightError(fmt::format("{}: no tensor \"{}\"", description_, name));
    return it->second;
  }
  std::string description_;
  std::map<std::string, Entry> entries_;
};

bool is_pickle_name(const fs::path& p) {
  const auto ext = p.extension().string();
  return ext == ".bin" || ext == ".pt" || ext == ".pth";
}

// Shards listed in an HF index file (weights/shard_index.h), each of which must exist.
std::vector<std::string> shards_from_index(const fs::path& index) {
  std::vector<std::string> shards;
  for (const auto& file : parse_shard_index(read_text_file(index.string()), index.string()).shard_files) {
    const auto path = (index.parent_path() / file).string();
    if (!fs::exists(path)) {
      throw WeightError(fmt::format("{}: lists shard {} which does not exist", index.string(), path));
    }
    shards.push_back(path);
  }
  return shards;
}

}  // namespace

std::shared_ptr<TensorSource> open_tensor_source(const std::string& path) {
  const fs::path p(path);
  auto source = std::make_shared<FileSetSource>(path);
  if (fs::is_regular_file(p)) {
    if (p.extension() == ".safetensors") {
      source->add_safetensors(path);
    } else if (is_pickle_name(p)) {
      source->add_pickle(path);
    } else if (p.filename().string().find(".index.json") != std::string::npos) {
      for (const auto& s : shards_from_index(p)) {
        is_pickle_name(s) ? source->add_pickle(s) : source->add_safetensors(s);
      }
    } else {
      throw WeightError(fmt::format("{}: unknown checkpoint type (expected .safetensors, .bin or an "
                                    "*.index.json)",
                                    path));
    }
    return source;
  }
  if (!fs::is_directory(p)) throw WeightError(fmt::format("{}: no such file or folder", path));
  for (const char* index : {"model.safetensors.index.json", "pytorch_model.bin.index.json"}) {
    if (fs::exists(p / index)) {
      for (const auto& s : shards_from_index(p / index)) {
        is_pickle_name(s) ? source->add_pickle(s) : source->add_safetensors(s);
      }
      return source;
    }
  }
  for (const char* single : {"model.safetensors", "pytorch_model.bin"}) {
    if (fs::exists(p / single)) {
      fs::path(single).extension() == ".bin" ? source->add_pickle((p / single).string())
                                             : source->add_safetensors((p / single).string());
      return source;
    }
  }
  throw WeightError(fmt::format("{}: folder has no model.safetensors, pytorch_model.bin or shard "
                                "index",
                                path));
}

namespace {
class CombinedSource : public TensorSource {
 public:
  explicit CombinedSource(std::vector<std::shared_ptr<TensorSource>> sources)
      : sources_(std::move(sources)) {
    for (size_t i = 0; i < sources_.size(); ++i) {
      for (const auto& n : sources_[i]->names()) {
        auto [it, inserted] = owner_.emplace(n, i);
        if (!inserted) {
          throw WeightError(fmt::format("tensor \"{}\" appears in both {} and {}", n,
                                        sources_[it->second]->origin(n), sources_[i]->origin(n)));
        }
      }
    }
  }
  std::vector<std::string> names() const override {
    std::vector<std::string> out;
    for (const auto& [n, i] : owner_) out.push_back(n);
    return out;
  }
  bool contains(const std::string& n) const override { return owner_.count(n) != 0; }
  std::vector<int64_t> shape(const std::string& n) const override { return src(n).shape(n); }
  std::string dtype(const std::string& n) const override { return src(n).dtype(n); }
  at::Tensor get(const std::string& n) const override { return src(n).get(n); }
  std::string origin(const std::string& n) const override { return src(n).origin(n); }
  std::string description() const override {
    std::string d;
    for (const auto& s : sources_) d += (d.empty() ? "" : " + ") + s->description();
    return d;
  }

 private:
  const TensorSource& src(const std::string& n) const {
    auto it = owner_.find(n);
    if (it == owner_.end()) throw WeightError(fmt::format("{}: no tensor \"{}\"", description(), n));
    return *sources_[it->second];
  }
  std::vector<std::shared_ptr<TensorSource>> sources_;
  std::map<std::string, size_t> owner_;
};
}  // namespace

std::shared_ptr<TensorSource> combine_sources(std::vector<std::shared_ptr<TensorSource>> sources) {
  if (sources.size() == 1) return sources.front();
  return std::make_shared<CombinedSource>(std::move(sources));
}

}  // namespace motif::weights
