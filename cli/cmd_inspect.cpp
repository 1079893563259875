// motif inspect PATH | --config CONFIG
//   PATH: layout, every tensor (name, dtype, shape) and parameter counts per part.
//   --config: parameter counts per part from shapes alone (model built on the meta device).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstdio>
#include <map>
#include <string>

#include "cli/commands.h"
#include "common/error.h"
#include "weights/checkpoint.h"
#include "weights/tensor_source.h"
#include "weights/weight_names.h"

namespace motif::cli {
namespace {

std::string part_of(const std::string& canonical) {
  for (const char* p : {"vision_tower.", "multi_modal_projector.", "language_model."}) {
    if (canonical.rfind(p, 0) == 0) return p;
  }
  return "other";
}

void print_counts(const std::map<std::string, int64_t>& counts) {
  int64_t total = 0;
  std::printf("%-26s %16s\n", "part", "parameters");
  for (const auto& [part, n] : counts) {
    std::printf("%-26s %16s\n", part.c_str(), fmt::format("{}", n).c_str());
    total += n;
  }
  std::printf("%-26s %16s\n", "total", fmt::format("{}", total).c_str());
}

void inspect_file(const std::string& path) {
  auto source = weights::open_tensor_source(path);
  const auto names = source->names();
  std::printf("source: %s\nlayout: %s\ntensors: %zu\n\n", source->description().c_str(),
              weights::layout_name(weights::detect_layout(names)).c_str(), names.size());
  std::map<std::string, int64_t> counts;
  for (const auto& name : names) {
    const auto shape = source->shape(name);
    int64_t numel = 1;
    for (auto d : shape) numel *= d;
    const auto canonical = weights::canonical_name(name);
    counts[canonical ? part_of(*canonical) : "other"] += numel;
    std::printf("%-80s %-5s [%s]\n", name.c_str(), source->dtype(name).c_str(),
                fmt::format("{}", fmt::join(shape, ", ")).c_str());
  }
  std::printf("\n");
  print_counts(counts);
}

void inspect_config(const std::string& config_path) {
  const auto config = model::load_config(config_path);
  model::Llava meta(config, at::TensorOptions().dtype(at::kFloat).device(at::kMeta));
  const auto c = weights::count_parameters(meta);
  const int64_t vision_full = weights::full_vision_tower_parameters(config.vision);
  std::printf("config: %s (%s)\n", config_path.c_str(), config.name.c_str());
  std::printf("%-44s %16s\n", "part", "parameters");
  std::printf("%-44s %16lld\n", "vision tower (checkpoint, all layers)", static_cast<long long>(vision_full));
  std::printf("%-44s %16lld\n", fmt::format("  used (layers 0..{}, no post_layernorm)",
                                            config.vision_layers_used() - 1).c_str(),
              static_cast<long long>(c.vision));
  std::printf("%-44s %16lld\n", "projector", static_cast<long long>(c.projector));
  std::printf("%-44s %16lld\n", "language model", static_cast<long long>(c.language));
  std::printf("%-44s %16lld\n", "total", static_cast<long long>(vision_full + c.projector + c.language));
  std::printf("%-44s %16lld\n", "total computed", static_cast<long long>(c.total()));
}

}  // namespace

Action register_inspect(CLI::App& app) {
  auto* cmd = app.add_subcommand("inspect", "list layout, tensors and parameter counts per part");
  auto path = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  cmd->add_option("path", *path, "checkpoint file or folder");
  cmd->add_option("--config", *config, "config.json, YAML or preset: counts from shapes alone");
  return [path, config] {
    if (!config->empty()) return inspect_config(*config);
    if (path->empty()) throw ConfigError("inspect: give a checkpoint PATH or --config CONFIG");
    inspect_file(*path);
  };
}

}  // namespace motif::cli
