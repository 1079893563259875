#include "weights/checkpoint.h"

#include <torch/torch.h>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/strings.h"
#include "common/mapped_pages.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"

namespace motif::weights {
namespace fs = std::filesystem;

model::LlavaConfig resolve_config(const ModelSpec& spec) {
  if (!spec.config.empty()) return model::load_config(spec.config);
  const fs::path w(spec.weights);
  const fs::path dir = fs::is_directory(w) ? w : w.parent_path();
  if (fs::exists(dir / "config.json")) return model::load_hf_config((dir / "config.json").string());
  throw ConfigError(fmt::format("{}: no config.json beside the weights; pass --config "
                                "(config.json, a YAML file or a preset: tiny, small, llava-1.5-7b)",
                                spec.weights));
}

LoadedModel load_model(const ModelSpec& spec) {
  LoadedModel out;
  out.config = resolve_config(spec);
  out.model = model::Llava(out.config, at::TensorOptions().dtype(spec.dtype));
  std::vector<std::shared_ptr<TensorSource>> sources{open_tensor_source(spec.weights)};
  if (!spec.vision.empty()) sources.push_back(open_tensor_source(spec.vision));
  out.report = load_weights(*out.model, out.config, *combine_sources(sources),
                            {spec.dtype, spec.keep_stored_dtype, {}});
  out.model->eval();
  return out;
}

void save_checkpoint(model::Llava& model, const model::LlavaConfig& config, const OutputTarget& out,
                     const SaveOptions& options) {
  std::map<std::string, at::Tensor> params;
  std::vector<TensorSpec> specs;
  for (const auto& item : model->named_parameters(/*recurse=*/true)) {
    params.emplace(item.key(), item.value().detach());
    specs.push_back({item.key(), options.dtype, item.value().sizes().vec()});
  }
  const auto produce = [&](const TensorSpec& spec) {
    const at::Tensor& value = params.at(spec.name);
    at::NoGradGuard no_grad;
    return (options.transform ? options.transform(spec.name, value) : value).to(options.dtype);
  };
  const auto written = [&](const TensorSpec& spec) {
    const at::Tensor& value = params.at(spec.name);
    if (options.drop_mapped_pages) drop_mapped_pages(value.data_ptr(), value.nbytes());
  };
  write_output_folder(out, [&](const std::string& tmp) {
    write_safetensors_streaming(tmp + "/model.safetensors", specs, produce, options.metadata, written);
    write_text_atomically(tmp + "/config.json", model::to_hf_config_json(config));
  });
}

ParamCounts count_parameters(model::Llava& model) {
  ParamCounts c;
  for (const auto& item : model->named_parameters(/*recurse=*/true)) {
    const auto& n = item.key();
    const int64_t numel = item.value().numel();
    if (n.rfind("vision_tower.", 0) == 0) c.vision += numel;
    else if (n.rfind("multi_modal_projector.", 0) == 0) c.projector += numel;
    else if (n.rfind("language_model.", 0) == 0) c.language += numel;
  }
  return c;
}

int64_t full_vision_tower_parameters(const model::ClipVisionConfig& v) {
  const int64_t d = v.hidden_size, m = v.intermediate_size;
  const int64_t per_layer = 4 * (d * d + d) + 2 * 2 * d + (m * d + m) + (d * m + d);
  const int64_t embeddings = d + d * v.num_channels * v.patch_size * v.patch_size + (v.num_patches() + 1) * d;
  return embeddings + 2 * d /*pre_layrnorm*/ + v.num_hidden_layers * per_layer + 2 * d /*post_layernorm*/;
}

void init_random_weights(model::Llava& model, uint64_t seed) {
  at::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  for (auto& item : model->named_parameters(/*recurse=*/true)) {
    const auto& n = item.key();
    auto p = item.value();
    auto values = at::empty(p.sizes(), at::TensorOptions().dtype(at::kFloat));
    const bool norm = n.find("norm") != std::string::npos || n.find("layrnorm") != std::string::npos;
    if (norm && ends_with(n, ".weight")) {
      values.fill_(1.0);
    } else if (ends_with(n, ".bias")) {
      values.zero_();
    } else {
      const bool wide = n.find("q_proj") != std::string::npos || n.find("k_proj") != std::string::npos ||
                        n.find("multi_modal_projector") != std::string::npos ||
                        n.find("lm_head") != std::string::npos;
      const double std = wide && p.dim() == 2 ? 1.0 / std::sqrt(static_cast<double>(p.size(1))) : 0.02;
      values.normal_(0.0, std, gen);
    }
    p.set_data(values.to(p.scalar_type()));
  }
}

}  // namespace motif::weights
