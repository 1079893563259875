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
#include "weights/weight_names.h"

namespace motif::weights {
namespace {
namespace fs = std::filesystem;

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }
// LayerNorm and RMSNorm tensors ("norm" also matches CLIP's "pre_layrnorm").
bool is_norm(const std::string& name) { return contains(name, "norm"); }
// config.json's "torch_dtype" for the stored dtype.
const char* torch_dtype_name(c10::ScalarType dtype) { return dtype == at::kBFloat16 ? "bfloat16" : "float32"; }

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
  j["torch_dtype"] = torch_dtype_name(dtype);
  j["vocab_size"] = config.text.vocab_size;
  return j.dump(2) + "\n";
}

// liuhaotian/llava-v1.5-7b's config.json keys: the LLM's LlamaConfig flat, the mm_* keys of LLaVA.
std::string original_config_json(const model::LlavaConfig& config, c10::ScalarType dtype) {
  const auto hf = nlohmann::ordered_json::parse(model::to_hf_config_json(config));
  nlohmann::ordered_json j;
  j["architectures"] = {"LlavaLlamaForCausalLM"};
  j["model_type"] = "llava";
  for (const auto& [key, value] : hf.at("text_config").items()) {
    if (key != "model_type") j[key] = value;
  }
  j["bos_token_id"] = 1;
  j["eos_token_id"] = 2;
  j["pad_token_id"] = 0;
  j["tie_word_embeddings"] = false;
  j["torch_dtype"] = torch_dtype_name(dtype);
  const auto& v = config.vision;
  const bool clip_l_336 = v.hidden_size == 1024 && v.num_hidden_layers == 24 && v.image_size == 336 && v.patch_size == 14;
  j["mm_vision_tower"] = clip_l_336 ? "openai/clip-vit-large-patch14-336" : std::string(kSeparateVisionFile);
  j["mm_hidden_size"] = v.hidden_size;
  j["mm_projector_type"] = "mlp2x_gelu";
  j["mm_vision_select_layer"] = config.vision_feature_layer;
  j["mm_vision_select_feature"] = "patch";
  j["image_aspect_ratio"] = "pad";
  j["mm_use_im_start_end"] = false;
  j["mm_use_im_patch_token"] = false;
  return j.dump(2) + "\n";
}

// The CLIP checkpoint's config.json beside its weights (CLIPConfig with the vision part only).
std::string clip_config_json(const model::LlavaConfig& config) {
  const auto hf = nlohmann::ordered_json::parse(model::to_hf_config_json(config));
  nlohmann::ordered_json j;
  j["architectures"] = {"CLIPModel"};
  j["model_type"] = "clip";
  j["vision_config"] = hf.at("vision_config");
  return j.dump(2) + "\n";
}

// A file of the checkpoint: its name under DIR and its tensors (as written).
struct PlannedFile {
  std::string name;
  std::vector<TensorSpec> tensors;
};


}  // namespace

ReleaseLayout parse_release_layout(const std::string& text, const std::string& where) {
  if (text == "llava-hf") return ReleaseLayout::kLlavaHf;
  if (text == "original") return ReleaseLayout::kOriginal;
  throw ConfigError(fmt::format("{}: \"{}\": expected llava-hf or original", where, text));
}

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
  const bool original = options.layout == ReleaseLayout::kOriginal;
  const model::LlavaConfig config = original ? requested : llava_hf_release_config(requested);
  config.validate();
  // The LLM + projector are sharded; the original layout's tower goes to its own CLIP file.
  std::vector<TensorSpec> sharded;
  PlannedFile vision{kSeparateVisionFile, {}};
  std::map<std::string, std::string> canonical;  // written name → the canonical name its values are drawn for
  for (auto& t : release_tensors(config)) {
    const bool tower = starts_with(t.name, "vision_tower.");
    std::string written = t.name;
    if (original) written = tower ? t.name.substr(std::string("vision_tower.").size()) : original_llava_name(t.name);
    canonical[written] = t.name;
    (original && tower ? vision.tensors : sharded).push_back({written, options.dtype, std::move(t.shape)});
  }
  const auto shards = plan_shards(sharded, options.shard_bytes);
  std::vector<PlannedFile> files;
  for (size_t s = 0; s < shards.size(); ++s) {
    PlannedFile f{shards.size() == 1 ? std::string("model.safetensors")
                                     : fmt::format("model-{:05d}-of-{:05d}.safetensors", s + 1, shards.size()),
                  shards[s]};
    files.push_back(std::move(f));
  }
  if (original) files.push_back(std::move(vision));

  RandomCheckpointSummary summary;
  uint64_t sharded_bytes = 0;
  for (const auto& f : files) {
    summary.files.push_back(f.name);
    for (const auto& t : f.tensors) summary.bytes += tensor_bytes(t);
    summary.tensors += static_cast<int64_t>(f.tensors.size());
  }
  for (const auto& t : sharded) sharded_bytes += tensor_bytes(t);
  summary.parameters = static_cast<int64_t>(summary.bytes / c10::elementSize(options.dtype));
  log_info("init: {} ({} parameters, {} tensors, {}), {} layout, {} shard{} of at most {}{}, seed {}", config.name,
           summary.parameters, summary.tensors, format_byte_size(summary.bytes), original ? "original" : "llava-hf",
           shards.size(), shards.size() == 1 ? "" : "s", format_byte_size(options.shard_bytes),
           original ? " + the CLIP file" : "", options.seed);

  write_output_folder(out, [&](const std::string& tmp) {
    const auto t0 = std::chrono::steady_clock::now();
    uint64_t written = 0;
    std::map<std::string, std::string> file_of;  // sorted by name, as HF writes the weight_map
    for (size_t i = 0; i < files.size(); ++i) {
      const auto& f = files[i];
      if (i < shards.size()) {
        for (const auto& t : f.tensors) file_of[t.name] = f.name;
      }
      fs::create_directories(fs::path(tmp + "/" + f.name).parent_path());
      write_safetensors_streaming(
          tmp + "/" + f.name, f.tensors,
          [&](const TensorSpec& spec) {
            return init_tensor({canonical.at(spec.name), spec.shape}, config, options.seed, options.dtype);
          },
          {{"producer", "motif init"}, {"seed", std::to_string(options.seed)}});
      for (const auto& t : f.tensors) written += tensor_bytes(t);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = static_cast<double>(written) / std::max(seconds, 1e-9);
      log_info("init: {} written ({}/{} files, {}/s, ETA {:.0f} s)", f.name, i + 1, files.size(),
               format_byte_size(static_cast<uint64_t>(rate)),
               static_cast<double>(summary.bytes - written) / std::max(rate, 1.0));
    }
    if (shards.size() > 1) {
      nlohmann::ordered_json index;
      index["metadata"] = {{"total_size", sharded_bytes}};
      index["weight_map"] = file_of;
      write_text_atomically(tmp + "/model.safetensors.index.json", index.dump(2) + "\n");
    }
    if (original) {
      write_text_atomically(tmp + "/config.json", original_config_json(config, options.dtype));
      write_text_atomically(tmp + "/" + fs::path(kSeparateVisionFile).parent_path().string() + "/config.json",
                            clip_config_json(config));
    } else {
      write_text_atomically(tmp + "/config.json", config_json(config, options.dtype));
    }
  });
  return summary;
}

}  // namespace motif::weights
