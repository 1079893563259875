#include "lora/lora_config.h"

#include <cmath>
#include <regex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/strings.h"

namespace motif::lora {
namespace {
using nlohmann::json;

// A key that must hold `expected` (or be absent / null) for this port to load the adapter.
void reject_unless(const json& j,
                   const std::string& path,
                   const char* key,
                   const json& expected,
                   const char* why) {
  if (!j.contains(key) || j.at(key).is_null() || j.at(key) == expected)
    return;
  throw ConfigError(fmt::format("{}: key \"{}\" = {} is not supported ({}); expected {}",
                                path,
                                key,
                                j.at(key).dump(),
                                why,
                                expected.dump()));
}

template <typename T>
T get_or(const json& j, const std::string& path, const char* key, T fallback) {
  if (!j.contains(key) || j.at(key).is_null())
    return fallback;
  try {
    return j.at(key).get<T>();
  } catch (const json::exception& e) {
    throw ConfigError(fmt::format(
        "{}: key \"{}\": wrong type ({}): {}", path, key, j.at(key).type_name(), e.what()));
  }
}

}  // namespace

double LoraConfig::scaling() const {
  const double rank = static_cast<double>(r);
  return use_rslora ? lora_alpha / std::sqrt(rank) : lora_alpha / rank;
}

bool LoraConfig::matches(const std::string& name) const {
  if (language_model_only && !starts_with(name, "language_model."))
    return false;
  if (!target_modules.empty()) {
    for (const auto& t : target_modules) {
      if (name == t || ends_with(name, "." + t))
        return true;
    }
    return false;
  }
  const std::regex re(target_regex.empty() ? std::string(kDefaultTargetRegex) : target_regex);
  return std::regex_match(name, re);
}

std::string LoraConfig::targets_description() const {
  if (!target_modules.empty()) {
    return fmt::format("list [{}]{}", fmt::join(target_modules, ", "),
                       language_model_only ? " (language model only)" : "");
  }
  return fmt::format("regex \"{}\"", target_regex.empty() ? kDefaultTargetRegex : target_regex);
}

void LoraConfig::validate(const std::string& where) const {
  if (r <= 0)
    throw ConfigError(fmt::format("{}: r = {} must be positive", where, r));
  if (!(lora_dropout >= 0.0 && lora_dropout < 1.0)) {
    throw ConfigError(fmt::format("{}: lora_dropout = {} must be in [0, 1)", where, lora_dropout));
  }
  if (!target_modules.empty() && !target_regex.empty()) {
    throw ConfigError(
        fmt::format("{}: give target_modules as a list or as a regex, not both", where));
  }
  if (bias != "none") {
    throw ConfigError(
        fmt::format("{}: bias = \"{}\" is not supported (only \"none\")", where, bias));
  }
  try {
    (void)std::regex(target_regex);
  } catch (const std::regex_error& e) {
    throw ConfigError(fmt::format(
        "{}: target_modules regex \"{}\" is invalid: {}", where, target_regex, e.what()));
  }
}

LoraConfig read_adapter_config(const std::string& path) {
  json j;
  try {
    j = json::parse(read_text_file(path));
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers past double
    throw ConfigError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  if (!j.is_object())
    throw ConfigError(fmt::format("{}: expected a JSON object", path));
  if (!j.contains("peft_type")) {
    throw ConfigError(fmt::format("{}: missing key \"peft_type\" (PEFT requires it)", path));
  }
  reject_unless(j, path, "peft_type", "LORA", "only LoRA adapters");
  reject_unless(j, path, "use_dora", false, "DoRA");
  reject_unless(j, path, "fan_in_fan_out", false, "Conv1D-style transposed weights");
  reject_unless(j, path, "bias", "none", "LoRA biases");
  reject_unless(j, path, "rank_pattern", json::object(), "per-module ranks");
  reject_unless(j, path, "alpha_pattern", json::object(), "per-module alphas");
  reject_unless(j, path, "layers_to_transform", nullptr, "layer subsets");
  reject_unless(j,
                path,
                "modules_to_save",
                nullptr,
                "the projector is stored in non_lora_trainables.safetensors instead");
  reject_unless(j, path, "layer_replication", nullptr, "layer replication");

  LoraConfig c;
  c.r = get_or<int64_t>(j, path, "r", 8);
  c.lora_alpha = get_or<double>(j, path, "lora_alpha", 8.0);
  c.lora_dropout = get_or<double>(j, path, "lora_dropout", 0.0);
  c.use_rslora = get_or<bool>(j, path, "use_rslora", false);
  c.bias = get_or<std::string>(j, path, "bias", "none");
  c.base_model_name_or_path = get_or<std::string>(j, path, "base_model_name_or_path", "");
  c.task_type = get_or<std::string>(j, path, "task_type", "CAUSAL_LM");
  if (j.contains("target_modules") && !j.at("target_modules").is_null()) {
    const auto& t = j.at("target_modules");
    if (t.is_string()) {
      c.target_regex = t.get<std::string>();
    } else if (t.is_array()) {
      c.target_modules = get_or<std::vector<std::string>>(j, path, "target_modules", {});
    } else {
      throw ConfigError(
          fmt::format("{}: key \"target_modules\": expected a string (regex) or a "
                      "list of names, got {}",
                      path,
                      t.type_name()));
    }
  }
  c.validate(path);
  return c;
}

std::string adapter_config_json(const LoraConfig& c) {
  json j;
  j["peft_type"] = "LORA";
  j["task_type"] = c.task_type;
  j["base_model_name_or_path"] = c.base_model_name_or_path;
  j["r"] = c.r;
  // Integral alphas are written as integers, as PEFT users write them.
  if (c.lora_alpha == std::floor(c.lora_alpha) && std::fabs(c.lora_alpha) < 1e15) {
    j["lora_alpha"] = static_cast<int64_t>(c.lora_alpha);
  } else {
    j["lora_alpha"] = c.lora_alpha;
  }
  j["lora_dropout"] = c.lora_dropout;
  j["bias"] = c.bias;
  j["use_rslora"] = c.use_rslora;
  j["fan_in_fan_out"] = false;
  j["init_lora_weights"] = true;
  j["inference_mode"] = true;
  if (!c.target_modules.empty()) {
    j["target_modules"] = c.target_modules;
  } else {
    j["target_modules"] =
        c.target_regex.empty() ? std::string(kDefaultTargetRegex) : c.target_regex;
  }
  j["modules_to_save"] = nullptr;
  return j.dump(2) + "\n";
}

}  // namespace motif::lora
