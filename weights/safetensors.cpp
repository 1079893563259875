#include "weights/safetensors.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/mapped_pages.h"

namespace motif::weights {
namespace {

struct DTypeEntry {
  const char* name;
  c10::ScalarType scalar;
};

const std::vector<DTypeEntry>& dtype_table() {
  static const std::vector<DTypeEntry> table = {
      {"F64", at::kDouble}, {"F32", at::kFloat}, {"F16", at::kHalf},  {"BF16", at::kBFloat16}, {"I64", at::kLong},
      {"I32", at::kInt},    {"I16", at::kShort}, {"I8", at::kChar},  {"U8", at::kByte},        {"BOOL", at::kBool},
  };
  return table;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw WeightError(fmt::format("{}: {}", path, what));
}

}  // namespace

c10::ScalarType dtype_to_scalar(const std::string& dtype, const std::string& where) {
  for (const auto& e : dtype_table()) {
    if (dtype == e.name) return e.scalar;
  }
  throw WeightError(fmt::format("{}: unsupported dtype \"{}\" (supported: F64 F32 F16 BF16 I64 I32 "
                                "I16 I8 U8 BOOL)",
                                where, dtype));
}

std::string dtype_name(c10::ScalarType type) {
  for (const auto& e : dtype_table()) {
    if (type == e.scalar) return e.name;
  }
  throw WeightError(fmt::format("cannot store tensors of type {} in safetensors",
                                c10::toString(type)));
}

std::shared_ptr<SafetensorsFile> SafetensorsFile::open(const std::string& path) {
  std::shared_ptr<SafetensorsFile> file(new SafetensorsFile());
  file->self_ = file;
  file->path_ = path;

  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    fail(path, "cannot stat");
  }
  const auto file_size = static_cast<uint64_t>(st.st_size);
  if (file_size < 8) {
    ::close(fd);
    fail(path, fmt::format("truncated: {} bytes, a safetensors file has at least 8", file_size));
  }
  void* map = ::mmap(nullptr, file_size, PROT_READ | PROT_WRITE, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) fail(path, "mmap failed");
  file->map_ = map;
  file->map_size_ = file_size;
  register_file_mapping(map, file_size);
  const auto* bytes = static_cast<const uint8_t*>(map);

  auto header = parse_safetensors_header(bytes, file_size, path);
  file->data_start_ = header.data_start;
  file->tensors_ = std::move(header.tensors);
  file->metadata_ = std::move(header.metadata);
  return file;
}

SafetensorsFile::~SafetensorsFile() {
  if (map_ == nullptr) return;
  unregister_file_mapping(map_);
  ::munmap(map_, map_size_);
}

const TensorInfo& SafetensorsFile::info(const std::string& name) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end()) throw WeightError(fmt::format("{}: no tensor \"{}\"", path_, name));
  return it->second;
}

at::Tensor SafetensorsFile::tensor(const std::string& name) const {
  const TensorInfo& i = info(name);
  auto* data = static_cast<uint8_t*>(map_) + data_start_ + i.begin;
  auto keep_alive = self_.lock();
  const auto type = dtype_to_scalar(i.dtype, fmt::format("{}: tensor \"{}\"", path_, name));
  auto options = at::TensorOptions().dtype(type);
  if (i.end == i.begin) return at::empty(i.shape, options);
  // Unaligned data (odd offsets in third-party files) is copied; aligned data is a view.
  if (reinterpret_cast<uintptr_t>(data) % dtype_size(i.dtype) != 0) {
    auto out = at::empty(i.shape, options);
    std::memcpy(out.data_ptr(), data, i.end - i.begin);
    return out;
  }
  return torch::from_blob(data, i.shape, [keep_alive](void*) {}, options);
}

uint64_t tensor_bytes(const TensorSpec& spec) {
  uint64_t n = c10::elementSize(spec.dtype);
  for (const int64_t d : spec.shape) n *= static_cast<uint64_t>(d);
  return n;
}

void write_safetensors_streaming(const std::string& path, std::vector<TensorSpec> specs,
                                 const std::function<at::Tensor(const TensorSpec&)>& produce,
                                 std::map<std::string, std::string> metadata,
                                 const std::function<void(const TensorSpec&)>& written) {
  std::set<std::string> names;
  for (const auto& spec : specs) {
    if (!names.insert(spec.name).second) {
      throw WeightError(fmt::format("{}: tensor \"{}\" given twice", path, spec.name));
    }
  }
  std::sort(specs.begin(), specs.end(), [](const TensorSpec& a, const TensorSpec& b) {
    const size_t aa = c10::elementSize(a.dtype), ab = c10::elementSize(b.dtype);
    if (aa != ab) return aa > ab;
    return a.name < b.name;
  });
  metadata.emplace("format", "pt");
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  nlohmann::ordered_json meta = nlohmann::ordered_json::object();
  for (const auto& [k, v] : metadata) meta[k] = v;
  header["__metadata__"] = meta;
  uint64_t offset = 0;
  for (const auto& spec : specs) {
    nlohmann::ordered_json entry;
    entry["dtype"] = dtype_name(spec.dtype);
    entry["shape"] = spec.shape;
    entry["data_offsets"] = {offset, offset + tensor_bytes(spec)};
    header[spec.name] = entry;
    offset += tensor_bytes(spec);
  }
  std::string text = header.dump();
  while (text.size() % 8 != 0) text.push_back(' ');
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw WeightError(fmt::format("{}: cannot open for writing", tmp));
    uint8_t len[8];
    const uint64_t n = text.size();
    for (int i = 0; i < 8; ++i) len[i] = static_cast<uint8_t>((n >> (8 * i)) & 0xff);
    out.write(reinterpret_cast<const char*>(len), 8);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    for (const auto& spec : specs) {
      const at::Tensor t = produce(spec).detach().to(at::kCPU).contiguous();
      if (t.scalar_type() != spec.dtype || t.sizes().vec() != spec.shape) {
        throw WeightError(fmt::format("{}: tensor \"{}\": produced {} {}, expected {} {}", path, spec.name,
                                      dtype_name(t.scalar_type()), t.sizes().vec(), dtype_name(spec.dtype),
                                      spec.shape));
      }
      out.write(static_cast<const char*>(t.data_ptr()), static_cast<std::streamsize>(tensor_bytes(spec)));
      if (!out) throw WeightError(fmt::format("{}: write failed at tensor \"{}\" (disk full?)", tmp, spec.name));
      if (written) written(spec);
    }
    out.flush();
    if (!out) throw WeightError(fmt::format("{}: write failed (disk full?)", tmp));
  });
}

void write_safetensors(const std::string& path,
                       const std::vector<std::pair<std::string, at::Tensor>>& tensors,
                       std::map<std::string, std::string> metadata) {
  std::vector<TensorSpec> specs;
  std::map<std::string, at::Tensor> by_name;
  for (const auto& [name, t] : tensors) {
    specs.push_back({name, t.scalar_type(), t.sizes().vec()});
    by_name.emplace(name, t);
  }
  write_safetensors_streaming(path, std::move(specs), [&](const TensorSpec& spec) { return by_name.at(spec.name); },
                              std::move(metadata));
}

}  // namespace motif::weights
