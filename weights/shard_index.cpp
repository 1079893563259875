#include "weights/shard_index.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/error.h"

namespace motif::weights {

namespace {

bool is_bare_file_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

}  // namespace

ShardIndex parse_shard_index(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw WeightError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  if (!j.is_object() || !j.contains("weight_map") || !j.at("weight_map").is_object()) {
    throw WeightError(fmt::format("{}: missing \"weight_map\" object", path));
  }
  ShardIndex index;
  for (const auto& [name, file] : j.at("weight_map").items()) {
    const std::string shard = file.is_string() ? file.get<std::string>() : std::string();
    if (!is_bare_file_name(shard)) {
      throw WeightError(fmt::format(
          "{}: weight_map[\"{}\"]: expected the file name of a shard beside the index, got {}", path, name,
          file.is_string() ? "\"" + shard + "\"" : std::string(file.type_name())));
    }
    if (std::find(index.shard_files.begin(), index.shard_files.end(), shard) == index.shard_files.end()) {
      index.shard_files.push_back(shard);
    }
    ++index.tensors;
  }
  if (index.tensors == 0) throw WeightError(fmt::format("{}: \"weight_map\" lists no tensor", path));
  return index;
}

}  // namespace motif::weights
