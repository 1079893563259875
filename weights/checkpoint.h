// Project checkpoints: a folder with model.safetensors (canonical llava-hf names) + config.json
// (HF LlavaConfig). `motif convert` writes them from any supported layout; everything loads them.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "common/output_policy.h"
#include "model/config.h"
#include "model/llava.h"
#include "weights/weight_loader.h"

namespace motif::weights {

struct LoadedModel {
  model::LlavaConfig config;
  model::Llava model{nullptr};
  LoadReport report;
};

struct ModelSpec {
  std::string weights;     // .safetensors / .bin / index file / folder
  std::string config;      // config.json, YAML, preset name; empty: <weights folder>/config.json
  std::string vision;      // optional separate CLIP checkpoint (liuhaotian/llava-v1.5-7b)
  c10::ScalarType dtype = at::kFloat;
  // Keep every tensor in the file's dtype instead of dtype (LoadOptions::keep_stored_dtype).
  bool keep_stored_dtype = false;
};

// Resolves the config, builds the model and loads the weights strictly.
LoadedModel load_model(const ModelSpec& spec);

// The config for a spec without loading weights (for tools that only need shapes).
model::LlavaConfig resolve_config(const ModelSpec& spec);

struct SaveOptions {
  c10::ScalarType dtype = at::kFloat;  // every tensor is stored in this dtype
  std::map<std::string, std::string> metadata;
  // The tensor stored for a parameter (default: the parameter itself), before the cast to dtype.
  std::function<at::Tensor(const std::string& name, const at::Tensor& value)> transform;
  // Hand each parameter's mapped pages back once it is written (common/mapped_pages.h), for
  // commands that stream a model through once: resident memory then holds about one tensor.
  bool drop_mapped_pages = false;
};

// Writes OUT/model.safetensors + OUT/config.json by the output policy (common/output_policy.h:
// temporary folder, marker, atomic swap; out.kind is kCheckpoint). Streamed: one parameter is
// transformed, cast, written and dropped at a time (write_safetensors_streaming).
void save_checkpoint(model::Llava& model, const model::LlavaConfig& config, const OutputTarget& out,
                     const SaveOptions& options);

// Parameter counts per part, from shapes (works on a model built on the meta device).
struct ParamCounts {
  int64_t vision = 0;       // as instantiated (layers up to the selected one)
  int64_t projector = 0;
  int64_t language = 0;
  int64_t total() const { return vision + projector + language; }
};
ParamCounts count_parameters(model::Llava& model);
// The full tower as checkpoints hold it (all layers + post_layernorm), from the config alone.
int64_t full_vision_tower_parameters(const model::ClipVisionConfig& vision);

// Random initialisation for generated models (tests, the embedded demo): N(0, 0.02) weights,
// N(0, 1/sqrt(fan_in)) for attention q/k, projector and lm_head, norms 1, biases 0.
void init_random_weights(model::Llava& model, uint64_t seed);

}  // namespace motif::weights
