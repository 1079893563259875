#include "weights/random_checkpoint.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/byte_size.h"
#include "common/error.h"
#include "common/hashing.h"
#include "common/log.h"
#include "common/strings.h"
#include "model/llava.h"
#include "weights/safetensors.h"

namespace motif::weights {
namespace {

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }
// LayerNorm and RMSNorm tensors ("norm" also matches CLIP's "pre_layrnorm").
bool is_norm(const std::string& name) { return contains(name, "norm"); }

// HF's sharding: in order, a tensor that would overflow a non-empty shard starts the next one.
std::vector<std::vector<TensorSpec>> plan_shards(const std::vector<TensorSpec>& tensors, uint64_t shard_bytes) {
  std::vector<std::vector<TensorSpec>> shards(1);
  uint64_t current = 0;
  for (const auto& t : tensors) {
    const uint64_t bytes = tensor_bytes(t);
    if (!shards.back().empty() && current + bytes > shard_bytes) {
      shards.emplace_back();
      current = 0;
    }
    shards.back().push_back(t);
    current += bytes;
  }
  return shards;
}

std::string config_json(const model::LlavaConfig& config, c10::ScalarType dtype) {
  auto j = nlohmann::ordered_json::parse(model::to_hf_config_json(config));
  // Keys llava-hf's config.json carries beside the ones motif reads.
  j["tie_word_embeddings"] = false;
  j["torch_dtype"] = dtype == at::kBFloat16 ? "bfloat16" : "float32";
  j["vocab_size"] = config.text.vocab_size;
  return j.dump(2) + "\n";
}

}  // namespace

model::LlavaConfig llava_hf_release_config(model::LlavaConfig config) {
  if (config.image_token_index < 0) {
    const int64_t vocab = config.text.vocab_size;
    config.image_token_index = vocab;
    config.pad_token_id = vocab + 1;
    config.text.vocab_size = (vocab + 2 + 63) / 64 * 64;
  }
  return config;
}

std::vector<ReleaseTensor> release_tensors(const model::LlavaConfig& config) {
  // The model instantiates only the vision layers it uses; a release holds them all.
  model::LlavaConfig full = config;
  full.vision_feature_layer = -1;
  model::Llava meta(full, at::TensorOptions().dtype(at::kFloat).device(at::kMeta));
  std::vector<ReleaseTensor> out;
  for (const auto& item : meta->named_parameters(/*recurse=*/true)) {
    out.push_back({item.key(), item.value().sizes().vec()});
  }
  const int64_t d = config.vision.hidden_size;
  for (const char* part : {"weight", "bias"}) {
    out.push_back({fmt::format("vision_tower.vision_model.post_layernorm.{}", part), {d}});
  }
  return out;
}

double init_std(const std::string& name, const model::LlavaConfig& config) {
  if (ends_with(name, ".bias") || is_norm(name)) return 0.0;
  const bool vision = contains(name, "vision_tower.");
  const bool residual_output = contains(name, "o_proj.") || contains(name, "down_proj.") ||
                               (vision && (contains(name, "out_proj.") || contains(name, "fc2.")));
  if (!residual_output) return 0.02;
  const int64_t layers = vision ? config.vision.num_hidden_layers : config.text.num_hidden_layers;
  return 0.02 / std::sqrt(2.0 * static_cast<double>(layers));
}

at::Tensor init_tensor(const ReleaseTensor& tensor, const model::LlavaConfig& config, uint64_t seed,
                       c10::ScalarType dtype) {
  const auto options = at::TensorOptions().dtype(at::kFloat);
  if (is_norm(tensor.name) && ends_with(tensor.name, ".weight")) return at::ones(tensor.shape, options).to(dtype);
  const double std = init_std(tensor.name, config);
  if (std == 0.0) return at::zeros(tensor.shape, options.dtype(dtype));
  // The tensor's own stream: its values do not depend on which tensors came before it.
  auto generator = at::make_generator<at::CPUGeneratorImpl>(splitmix64(seed ^ fnv1a64(tensor.name)));
  return at::empty(tensor.shape, options).normal_(0.0, std, generator).to(dtype);
}

RandomCheckpointSummary write_random_checkpoint(const model::LlavaConfig& requested, const OutputTarget& out,
                                                const RandomCheckpointOptions& options) {
  if (options.dtype != at::kBFloat16 && options.dtype != at::kFloat) {
    throw ConfigError("init: --dtype: expected bf16 or f32");
  }
  const model::LlavaConfig config = llava_hf_release_config(requested);
  config.validate();
  std::vector<TensorSpec> tensors;
  for (auto& t : release_tensors(config)) tensors.push_back({std::move(t.name), options.dtype, std::move(t.shape)});
  const auto shards = plan_shards(tensors, options.shard_bytes);
  RandomCheckpointSummary summary;
  for (const auto& t : tensors) summary.bytes += tensor_bytes(t);
  summary.parameters = static_cast<int64_t>(summary.bytes / c10::elementSize(options.dtype));
  summary.tensors = static_cast<int64_t>(tensors.size());
  for (size_t s = 0; s < shards.size(); ++s) {
    summary.files.push_back(shards.size() == 1 ? std::string("model.safetensors")
                                               : fmt::format("model-{:05d}-of-{:05d}.safetensors", s + 1, shards.size()));
  }
  log_info("init: {} ({} parameters, {} tensors, {}) in {} shard{} of at most {}, seed {}", config.name,
           summary.parameters, summary.tensors, format_byte_size(summary.bytes), shards.size(),
           shards.size() == 1 ? "" : "s", format_byte_size(options.shard_bytes), options.seed);

  write_output_folder(out, [&](const std::string& tmp) {
    const auto t0 = std::chrono::steady_clock::now();
    uint64_t written = 0;
    std::map<std::string, std::string> file_of;  // sorted by name, as HF writes the weight_map
    for (size_t s = 0; s < shards.size(); ++s) {
      for (const auto& t : shards[s]) file_of[t.name] = summary.files[s];
      write_safetensors_streaming(
          tmp + "/" + summary.files[s], shards[s],
          [&](const TensorSpec& spec) {
            return init_tensor({spec.name, spec.shape}, config, options.seed, options.dtype);
          },
          {{"producer", "motif init"}, {"seed", std::to_string(options.seed)}});
      for (const auto& t : shards[s]) written += tensor_bytes(t);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = static_cast<double>(written) / std::max(seconds, 1e-9);
      log_info("init: {} written ({}/{} shards, {}/s, ETA {:.0f} s)", summary.files[s], s + 1, shards.size(),
               format_byte_size(static_cast<uint64_t>(rate)),
               static_cast<double>(summary.bytes - written) / std::max(rate, 1.0));
    }
    if (shards.size() > 1) {
      nlohmann::ordered_json index;
      index["metadata"] = {{"total_size", summary.bytes}};
      index["weight_map"] = file_of;
      write_text_atomically(tmp + "/model.safetensors.index.json", index.dump(2) + "\n");
    }
    write_text_atomically(tmp + "/config.json", config_json(config, options.dtype));
  });
  return summary;
}

}  // namespace motif::weights
