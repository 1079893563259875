#include "common/yaml_reader.h"

#include <filesystem>

#include <map>

#include "common/install_paths.h"

namespace motif {

std::string yaml_mark(const YAML::Node& node, const std::string& file) {
  const auto m = node.Mark();
  if (m.line < 0) return file;
  return fmt::format("{}:{}:{}", file, m.line + 1, m.column + 1);
}

YamlReader::YamlReader(const YAML::Node& node, std::string file, std::string prefix)
    : node_(node), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (!node_.IsMap()) {
    throw ConfigError(fmt::format("{}: {}: expected a mapping", yaml_mark(node_, file_),
                                  prefix_.empty() ? "<top level>" : prefix_));
  }
  // yaml-cpp keeps both entries of a repeated key and reads the first: a silent loss of the second.
  std::map<std::string, YAML::Node> first;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) continue;
    const auto key = kv.first.Scalar();
    const auto [it, fresh] = first.emplace(key, kv.first);
    if (!fresh) {
      throw ConfigError(fmt::format("{}: {}{}: duplicate key (first at {}); merge the two", yaml_mark(kv.first, file_),
                                    prefix_, key, yaml_mark(it->second, file_)));
    }
  }
}

namespace {

bool is_command_line_value(const YAML::Node& value) {
  // Values parsed from "--set key=value" are documents of their own: they start at 0:0, where no
  // value of a mapping file can (its first key is there).
  const auto m = value.Mark();
  return m.line == 0 && m.column == 0;
}

}  // namespace

std::string value_origin(const YAML::Node& value, const std::string& file) {
  return is_command_line_value(value) ? "--set" : yaml_mark(value, file);
}

YAML::Node YamlReader::child(const char* key) {
  seen_.insert(key);
  return node_[key];
}

void YamlReader::reject_unknown() const {
  for (const auto& kv : node_) {
    const auto key = kv.first.as<std::string>();
    if (!seen_.count(key)) {
      throw ConfigError(fmt::format("{}: {}{}: unknown key", yaml_mark(kv.first, file_), prefix_, key));
    }
  }
}

void YamlReader::fail(const char* key, const std::string& what) const {
  const YAML::Node v = node_[key];
  throw ConfigError(fmt::format("{}: {}{}: {}", v ? value_origin(v, file_) : yaml_mark(node_, file_), prefix_, key, what));
}

void apply_yaml_override(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(fmt::format("--set \"{}\": expected key.sub=value", assignment));
  }
  const std::string key = assignment.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("--set \"{}\": value is not valid YAML: {}", assignment, e.msg));
  }
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // yaml-cpp nodes are handles: walk by re-binding copies, assigning at the leaf.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next || next.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    }
    if (!next.IsMap()) {
      throw ConfigError(fmt::format("--set \"{}\": \"{}\" is not a mapping", assignment, parts[i]));
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

YAML::Node load_yaml_file(const std::string& path, const std::string& what) {
  const std::string resolved = resolve_shipped(path);
  std::error_code ec;
  if (std::filesystem::is_directory(resolved, ec)) {
    throw ConfigError(fmt::format("{}: is a folder; {} is a YAML file", path, what));
  }
  try {
    return YAML::LoadFile(resolved);
  } catch (const YAML::BadFile&) {
    throw ConfigError(fmt::format("{}: cannot open {}", path, what));
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}:{}:{}: {}", resolved, e.mark.line + 1, e.mark.column + 1, e.msg));
  }
}

}  // namespace motif
