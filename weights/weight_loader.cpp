#include "weights/weight_loader.h"

#include <torch/torch.h>

#include <map>
#include <regex>
#include <set>

#include "common/error.h"
#include "model/module_util.h"

namespace motif::weights {
namespace {

// CLIP encoder layers at or past `used` are never computed (feature layer -2 skips the last).
bool is_unused_vision_layer(const std::string& canonical, int64_t used) {
  static const std::regex re(R"(^vision_tower\.vision_model\.encoder\.layers\.(\d+)\.)");
  std::smatch m;
  return std::regex_search(canonical, m, re) && std::stoll(m[1].str()) >= used;
}

std::string list(const std::vector<std::string>& items, size_t max_items = 25) {
  std::string s;
  for (size_t i = 0; i < items.size() && i < max_items; ++i) s += "\n    " + items[i];
  if (items.size() > max_items) s += fmt::format("\n    ... and {} more", items.size() - max_items);
  return s;
}

}  // namespace

LoadReport load_weights(torch::nn::Module& model, const model::LlavaConfig& config,
                        const TensorSource& source, const LoadOptions& options) {
  LoadReport report;
  const auto names = source.names();
  report.layout = detect_layout(names);
  auto params = model.named_parameters(/*recurse=*/true);
  std::set<std::string> filled;
  std::vector<std::string> unexpected, wrong_shape;
  std::map<std::string, std::string> canonical_origin;
  const int64_t vision_used = config.vision_layers_used();
  at::NoGradGuard no_grad;
  for (const auto& name : names) {
    const auto canonical = canonical_name(name);
    if (!canonical) {
      unexpected.push_back(fmt::format("{} (from {}): no known layout has this name", name,
                                       source.origin(name)));
      continue;
    }
    if (is_known_unused(*canonical) || is_unused_vision_layer(*canonical, vision_used)) {
      report.skipped.push_back(name);
      continue;
    }
    auto* param = params.find(*canonical);
    if (param == nullptr) {
      unexpected.push_back(fmt::format("{} (from {}): the model has no parameter {}", name,
                                       source.origin(name), *canonical));
      continue;
    }
    if (!filled.insert(*canonical).second) {
      unexpected.push_back(fmt::format("{} (from {}): {} already loaded from {} ", name,
                                       source.origin(name), *canonical, canonical_origin[*canonical]));
      continue;
    }
    canonical_origin[*canonical] = source.origin(name);
    const auto shape = source.shape(name);
    if (at::IntArrayRef(shape) != param->sizes()) {
      wrong_shape.push_back(fmt::format("{} (from {}): expected {}, got {}", name, source.origin(name),
                                        shape_str(param->sizes()), shape_str(shape)));
      continue;
    }
    auto t = source.get(name);
    if (!options.keep_stored_dtype && t.scalar_type() != options.dtype) t = t.to(options.dtype);
    param->set_data(t);
    ++report.loaded;
  }
  std::vector<std::string> missing;
  for (const auto& item : params) {
    if (filled.count(item.key())) continue;
    bool optional = false;
    for (const auto& p : options.optional_prefixes) optional |= item.key().rfind(p, 0) == 0;
    if (!optional) missing.push_back(fmt::format("{} {}", item.key(), shape_str(item.value().sizes())));
  }
  if (!missing.empty() || !unexpected.empty() || !wrong_shape.empty()) {
    // The first line is the whole finding; the tensors follow, one list per kind.
    std::vector<std::string> counts;
    if (!missing.empty()) counts.push_back(fmt::format("{} missing", missing.size()));
    if (!wrong_shape.empty()) counts.push_back(fmt::format("{} of the wrong shape", wrong_shape.size()));
    if (!unexpected.empty()) counts.push_back(fmt::format("{} unexpected", unexpected.size()));
    std::string msg = fmt::format("cannot load {} (layout: {}): {} tensor(s), listed below", source.description(),
                                  layout_name(report.layout), fmt::join(counts, ", "));
    if (!missing.empty()) msg += fmt::format("\n  {} missing tensor(s):{}", missing.size(), list(missing));
    if (!wrong_shape.empty()) {
      msg += fmt::format("\n  {} tensor(s) of the wrong shape:{}", wrong_shape.size(), list(wrong_shape));
    }
    if (!unexpected.empty()) {
      msg += fmt::format("\n  {} unexpected tensor(s):{}", unexpected.size(), list(unexpected));
    }
    if (!missing.empty() && report.layout == Layout::kOriginalLlava &&
        std::any_of(missing.begin(), missing.end(),
                    [](const std::string& s) { return s.rfind("vision_tower.", 0) == 0; })) {
      msg += "\n  hint: liuhaotian/llava-v1.5-7b ships without the vision tower; pass the CLIP "
             "checkpoint (openai/clip-vit-large-patch14-336) with --vision";
    }
    throw WeightError(msg);
  }
  return report;
}

}  // namespace motif::weights
