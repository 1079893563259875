#include "cli/model_options.h"

#include "common/error.h"

namespace motif::cli {

c10::ScalarType parse_dtype(const std::string& name) {
  if (name == "f32" || name == "fp32" || name == "float32") return at::kFloat;
  if (name == "bf16" || name == "bfloat16") return at::kBFloat16;
  if (name == "f16" || name == "fp16" || name == "float16") return at::kHalf;
  throw ConfigError(fmt::format("--dtype \"{}\": expected f32, bf16 or f16", name));
}

weights::ModelSpec ModelOptions::spec() const {
  weights::ModelSpec s;
  s.weights = weights;
  s.config = config;
  s.vision = vision;
  s.dtype = parse_dtype(dtype);
  return s;
}

std::shared_ptr<ModelOptions> add_model_options(CLI::App* cmd, bool required) {
  auto o = std::make_shared<ModelOptions>();
  auto* m = cmd->add_option("--model", o->weights, "weights: .safetensors/.bin file or checkpoint folder");
  if (required) m->required();
  cmd->add_option("--config", o->config,
                  "config.json, YAML file or preset (default: config.json beside the weights)");
  cmd->add_option("--vision", o->vision, "separate CLIP checkpoint (liuhaotian/llava-v1.5-7b)");
  cmd->add_option("--dtype", o->dtype, "weight dtype in memory: f32 (default) or bf16");
  return o;
}

}  // namespace motif::cli
