#include "weights/safetensors_header.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <climits>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "common/error.h"

namespace motif::weights {
namespace {

constexpr uint64_t kMaxHeaderSize = 100'000'000;  // safetensors MAX_HEADER_SIZE

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw WeightError(fmt::format("{}: {}", path, what));
}

}  // namespace

size_t dtype_size(const std::string& dtype) {
  static const std::pair<const char*, size_t> sizes[] = {{"F64", 8}, {"F32", 4}, {"F16", 2}, {"BF16", 2}, {"I64", 8},
                                                         {"I32", 4}, {"I16", 2}, {"I8", 1},  {"U8", 1},   {"BOOL", 1}};
  for (const auto& [name, size] : sizes) {
    if (dtype == name) return size;
  }
  throw WeightError(fmt::format("unsupported safetensors dtype \"{}\"", dtype));
}

SafetensorsHeader parse_safetensors_header(const uint8_t* bytes, uint64_t file_size, const std::string& path) {
  if (file_size < 8) fail(path, fmt::format("truncated: {} bytes, a safetensors file has at least 8", file_size));
  SafetensorsHeader h;
  uint64_t header_size = 0;
  for (int i = 7; i >= 0; --i) header_size = (header_size << 8) | bytes[i];
  if (header_size > kMaxHeaderSize) {
    fail(path, fmt::format("header length {} exceeds the limit of {} bytes (not a safetensors file?)",
                           header_size, kMaxHeaderSize));
  }
  if (header_size + 8 > file_size) {
    fail(path, fmt::format("truncated: header claims {} bytes but the file has only {} after the "
                           "length prefix",
                           header_size, file_size - 8));
  }
  const std::string header(reinterpret_cast<const char*>(bytes + 8), header_size);
  if (header.empty() || header[0] != '{') fail(path, "header does not start with '{'");

  // Detect duplicate top-level keys, which nlohmann would silently merge.
  std::set<std::string> seen;
  std::string duplicate;
  nlohmann::json::parser_callback_t on_event = [&](int depth, nlohmann::json::parse_event_t event,
                                                   nlohmann::json& parsed) {
    if (event == nlohmann::json::parse_event_t::key && depth == 1) {
      const auto key = parsed.get<std::string>();
      if (!seen.insert(key).second) duplicate = key;
    }
    return true;
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(header, on_event);
  } catch (const std::exception& e) {
    fail(path, fmt::format("header is not valid JSON: {}", e.what()));
  }
  if (!duplicate.empty()) fail(path, fmt::format("tensor \"{}\" appears twice in the header", duplicate));
  if (!j.is_object()) fail(path, "header is not a JSON object");

  h.data_start = 8 + header_size;
  const uint64_t data_size = file_size - h.data_start;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& name = it.key();
    if (name == "__metadata__") {
      if (!it.value().is_object()) fail(path, "__metadata__ is not an object");
      for (auto m = it.value().begin(); m != it.value().end(); ++m) {
        if (!m.value().is_string()) {
          fail(path, fmt::format("__metadata__[\"{}\"] is not a string", m.key()));
        }
        h.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const auto& v = it.value();
    const auto where = fmt::format("{}: tensor \"{}\"", path, name);
    if (!v.is_object() || !v.contains("dtype") || !v.contains("shape") ||
        !v.contains("data_offsets")) {
      throw WeightError(where + ": entry needs dtype, shape and data_offsets");
    }
    TensorInfo info;
    info.name = name;
    try {
      info.dtype = v.at("dtype").get<std::string>();
      info.shape = v.at("shape").get<std::vector<int64_t>>();
      const auto offsets = v.at("data_offsets").get<std::vector<uint64_t>>();
      if (offsets.size() != 2) throw WeightError(where + ": data_offsets must have 2 entries");
      info.begin = offsets[0];
      info.end = offsets[1];
    } catch (const nlohmann::json::exception& e) {
      throw WeightError(fmt::format("{}: malformed entry: {}", where, e.what()));
    }
    const size_t elem = dtype_size(info.dtype);
    uint64_t numel = 1, nbytes = 0;
    for (auto d : info.shape) {
      if (d < 0) throw WeightError(where + ": negative dimension");
      if (__builtin_mul_overflow(numel, static_cast<uint64_t>(d), &numel)) {
        throw WeightError(fmt::format("{}: shape {} has more elements than 64 bits count", where, fmt::join(info.shape, "x")));
      }
    }
    if (__builtin_mul_overflow(numel, static_cast<uint64_t>(elem), &nbytes) || numel > static_cast<uint64_t>(INT64_MAX)) {
      throw WeightError(fmt::format("{}: {} {} needs more bytes than 64 bits count", where, info.dtype,
                                    fmt::join(info.shape, "x")));
    }
    if (info.end < info.begin) throw WeightError(where + ": data_offsets end < begin");
    if (info.end > data_size) {
      throw WeightError(fmt::format("{}: data_offsets [{}, {}] run past the data buffer of {} bytes "
                                    "(truncated file?)",
                                    where, info.begin, info.end, data_size));
    }
    if (info.end - info.begin != nbytes) {
      throw WeightError(fmt::format("{}: {} {} needs {} bytes but data_offsets span {}", where,
                                    info.dtype, fmt::join(info.shape, "x"), nbytes,
                                    info.end - info.begin));
    }
    ranges.emplace_back(info.begin, info.end);
    h.tensors.emplace(name, std::move(info));
  }
  std::sort(ranges.begin(), ranges.end());
  uint64_t cursor = 0;
  for (const auto& [b, e] : ranges) {
    if (b < cursor) fail(path, fmt::format("tensor data ranges overlap at byte {}", b));
    if (b > cursor) fail(path, fmt::format("hole in the data buffer at bytes [{}, {})", cursor, b));
    cursor = e;
  }
  if (cursor != data_size) {
    fail(path, fmt::format("data buffer has {} bytes but tensors cover {}", data_size, cursor));
  }
  return h;
}

}  // namespace motif::weights
