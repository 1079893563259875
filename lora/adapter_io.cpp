#include "lora/adapter_io.h"

#include <filesystem>
#include <map>
#include <optional>
#include <unistd.h>

#include <torch/torch.h>

#include "common/atomic_file.h"
#include "common/output_policy.h"
#include "common/error.h"
#include "common/log.h"
#include "common/strings.h"
#include "lora/inject.h"
#include "model/module_util.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"
#include "weights/weight_names.h"

namespace motif::lora {
namespace fs = std::filesystem;

namespace {

const std::string kPeftPrefix = "base_model.model.";

std::vector<std::pair<std::string, at::Tensor>> projector_tensors(model::Llava& model) {
  std::vector<std::pair<std::string, at::Tensor>> out;
  for (const auto& item : model->multi_modal_projector->named_parameters(/*recurse=*/true)) {
    out.emplace_back(kPeftPrefix + "multi_modal_projector." + item.key(),
                     item.value().detach().to(at::kFloat).contiguous());
  }
  return out;
}

// A file key → canonical parameter name (llava-hf < 4.52), through weight_names.h, so adapters
// saved against the original LLaVA or the new llava-hf layout load too. nullopt if unknown.
std::optional<std::string> canonical_key(const std::string& key) {
  if (key.rfind(kPeftPrefix, 0) != 0)
    return std::nullopt;
  std::string rest = key.substr(kPeftPrefix.size());
  for (const char* tail : {".lora_A.weight", ".lora_B.weight"}) {
    if (ends_with(rest, tail)) {
      const std::string module = rest.substr(0, rest.size() - std::string(tail).size());
      auto canonical = weights::canonical_name(module + ".weight");
      if (!canonical)
        return std::nullopt;
      return canonical->substr(0, canonical->size() - 7) + tail;  // drop ".weight"
    }
  }
  return weights::canonical_name(rest);
}

std::optional<std::string> find_file(const fs::path& dir,
                                     std::initializer_list<const char*> names) {
  for (const char* n : names) {
    if (fs::exists(dir / n))
      return (dir / n).string();
  }
  return std::nullopt;
}

// Copies every tensor of `source` into `targets` (canonical name → parameter); collects problems.
void fill(const weights::TensorSource& source,
          std::map<std::string, at::Tensor>& targets,
          std::map<std::string, bool>& filled,
          std::vector<std::string>& problems) {
  at::NoGradGuard no_grad;
  for (const auto& key : source.names()) {
    auto canonical = canonical_key(key);
    auto it = canonical ? targets.find(*canonical) : targets.end();
    if (it == targets.end()) {
      problems.push_back(
          fmt::format("{}: unexpected key \"{}\" (no LoRA target or projector "
                      "parameter of this model has that name)",
                      source.origin(key),
                      key));
      continue;
    }
    if (filled[it->first]) {
      problems.push_back(
          fmt::format("{}: key \"{}\" fills {} a second time", source.origin(key), key, it->first));
      continue;
    }
    const auto shape = source.shape(key);
    if (it->second.sizes().vec() != shape) {
      problems.push_back(fmt::format("{}: key \"{}\" has shape {}, expected {}",
                                     source.origin(key),
                                     key,
                                     shape_str(shape),
                                     shape_str(it->second.sizes())));
      continue;
    }
    it->second.copy_(source.get(key));
    filled[it->first] = true;
  }
}

// True when some LoRA key of `source` belongs to the vision tower (any key layout).
bool has_vision_tower_lora(const weights::TensorSource& source) {
  for (const auto& key : source.names()) {
    const auto canonical = canonical_key(key);
    if ((canonical && starts_with(*canonical, "vision_tower.")) ||
        key.find("vision_tower") != std::string::npos)
      return true;
  }
  return false;
}

}  // namespace

void save_adapter(const std::string& dir, const Adapter& adapter, model::Llava& model) {
  write_output_folder({dir, OutputKind::kAdapter}, [&](const std::string& tmp) {
    std::vector<std::pair<std::string, at::Tensor>> lora;
    for (auto& item : adapter.named_parameters()) {
      lora.emplace_back(item.first, item.second.detach().to(at::kFloat).contiguous());
    }
    write_text_atomically(tmp + "/" + kAdapterConfigFile, adapter_config_json(adapter.config()));
    weights::write_safetensors(tmp + "/" + kAdapterWeightsFile, lora);
    weights::write_safetensors(tmp + "/" + kProjectorFile, projector_tensors(model));
  });
}

Adapter load_adapter(const std::string& dir_str, model::Llava& model) {
  const fs::path dir(dir_str);
  const auto config_path = (dir / kAdapterConfigFile).string();
  if (!fs::exists(config_path)) {
    throw ConfigError(fmt::format("{}: missing (not a PEFT adapter folder?)", config_path));
  }
  auto config = read_adapter_config(config_path);
  auto weights = find_file(dir, {kAdapterWeightsFile, "adapter_model.bin"});
  if (!weights) {
    throw WeightError(
        fmt::format("{}: no adapter_model.safetensors or adapter_model.bin", dir_str));
  }
  auto lora_source = weights::open_tensor_source(*weights);
  // A plain target list matches CLIP's q/k/v_proj by suffix too. LLaVA's train.py wraps the model
  // with PEFT before the vision tower loads, so its folders (the released MotIF checkpoints) hold
  // LoRA for the language model only: without vision-tower keys, the list means exactly that.
  if (!config.target_modules.empty() && !has_vision_tower_lora(*lora_source)) {
    config.language_model_only = true;
    log_info("{}: target_modules is a plain list and {} holds no vision-tower LoRA: applied to the "
             "language model only (as LLaVA trained it)", config_path, *weights);
  }
  auto adapter = inject_lora(model, config, /*seed=*/0);
  try {
    std::map<std::string, at::Tensor> targets;
    std::map<std::string, bool> filled;
    for (const auto& l : adapter.layers()) {
      targets[l.module + ".lora_A.weight"] = l.delta->lora_A();
      targets[l.module + ".lora_B.weight"] = l.delta->lora_B();
    }
    auto projector_path = find_file(dir, {kProjectorFile, "non_lora_trainables.bin"});
    auto params = model->named_parameters(/*recurse=*/true);
    for (const auto& item : params) {
      if (item.key().rfind("multi_modal_projector.", 0) == 0)
        targets[item.key()] = item.value();
    }
    std::vector<std::string> problems;
    fill(*lora_source, targets, filled, problems);
    if (projector_path)
      fill(*weights::open_tensor_source(*projector_path), targets, filled, problems);
    for (const auto& l : adapter.layers()) {
      for (char which : {'A', 'B'}) {
        const auto name = l.module + ".lora_" + std::string(1, which) + ".weight";
        if (!filled[name]) {
          problems.push_back(fmt::format("{}: missing key \"{}\" (target of {} in {})",
                                         *weights,
                                         adapter_key(l.module, which),
                                         config.targets_description(),
                                         config_path));
        }
      }
    }
    size_t projector_filled = 0, projector_total = 0;
    for (const auto& item : targets) {
      if (item.first.rfind("multi_modal_projector.", 0) != 0)
        continue;
      ++projector_total;
      if (filled[item.first])
        ++projector_filled;
    }
    if (projector_filled != 0 && projector_filled != projector_total) {
      problems.push_back(fmt::format("{}: only {} of the {} projector tensors are present",
                                     projector_path.value_or(*weights),
                                     projector_filled,
                                     projector_total));
    }
    if (!problems.empty()) {
      throw WeightError(fmt::format("adapter {}: {} problem(s):\n  {}",
                                    dir_str,
                                    problems.size(),
                                    fmt::join(problems, "\n  ")));
    }
    log_info("loaded adapter {} ({} LoRA modules{})",
             dir_str,
             adapter.layers().size(),
             projector_path ? ", projector from " + *projector_path : "");
  } catch (...) {
    adapter.unload();
    throw;
  }
  return adapter;
}

}  // namespace motif::lora
