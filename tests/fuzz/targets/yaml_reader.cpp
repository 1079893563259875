// The strict YAML reader every config goes through: duplicate keys, typed fields, nested
// mappings, unknown keys.
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "common/error.h"
#include "common/yaml_reader.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(yaml_reader) {
  try {
    const YAML::Node root = YAML::Load(std::string(reinterpret_cast<const char*>(data), size));
    if (!root.IsMap()) return 0;
    motif::YamlReader top(root, "input.yaml", "");
    int64_t steps = 0;
    double lr = 0;
    bool flag = false;
    std::string name;
    std::vector<std::string> modules;
    top.get("max_steps", steps);
    top.get("lr", lr);
    top.get("enabled", flag);
    top.get("name", name);
    top.get("target_modules", modules);
    if (auto child = top.child("train"); child && child.IsMap()) {
      motif::YamlReader sub(child, "input.yaml", "train.");
      sub.get("batch_size", steps);
      sub.reject_unknown();
    }
    top.reject_unknown();
  } catch (const motif::Error&) {
  } catch (const YAML::Exception&) {  // yaml-cpp's own syntax errors: load_yaml_file turns them into ConfigError
  }
  return 0;
}
