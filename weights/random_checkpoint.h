// `motif init`: a randomly initialised LLaVA-1.5 checkpoint laid out as a real release is, so
// every command can run at full size without the real weights. Two layouts:
//
// llava-hf (llava-hf/llava-1.5-7b-hf):
//   DIR/model-0000N-of-0000M.safetensors  shards of at most shard_bytes (HF's rule: a tensor starts
//                                         a new shard when it would overflow the current one)
//   DIR/model.safetensors.index.json      {"metadata": {"total_size"}, "weight_map": {name: shard}}
//                                         (one shard: DIR/model.safetensors and no index)
//   DIR/config.json                       llava-hf's keys (model/config.h to_hf_config_json)
//
// Every tensor a release holds is written, the whole vision tower included (all layers and
// post_layernorm, which LLaVA does not use). A config in the original LLaVA convention (<image> as
// -200 in input ids) gets llava-hf's vocabulary: <image> = vocab, <pad> = vocab + 1, padded to a
// multiple of 64 (32000 → 32064, image 32000, pad 32001), as the llava-hf conversion did.
//
// original (liuhaotian/llava-v1.5-7b + openai/clip-vit-large-patch14-336):
//   DIR/model-0000N-of-0000M.safetensors  the LLM and projector under liuhaotian's names
//                                         (model.layers.*, model.mm_projector.{0,2}.*, lm_head.*),
//                                         sharded and indexed as above; no vision tower
//   DIR/config.json                       liuhaotian's keys (LlavaLlamaForCausalLM, mm_* keys)
//   DIR/clip-vision/model.safetensors     the tower as CLIP names it (vision_model.*), for --vision;
//                                         CLIP's text tower is not written (LLaVA never reads it)
// The config is written as given (liuhaotian's releases keep the 32000 vocabulary). The real
// release stores torch.save pickles (pytorch_model-0000N-of-00002.bin); motif reads those but
// writes no pickles, so this layout differs from it in file format only, not in names or shapes.
// liuhaotian's config.json does not describe the vision tower: commands reading this layout take
// --config (the config given to init).
//
// Streaming: one tensor is generated, written and dropped at a time (write_safetensors_streaming),
// so memory peaks at one tensor (the 32064 × 4096 embedding: 0.5 GB in fp32 while it is drawn).
// Values depend only on the seed and the tensor's name, not on shard size or order.
//
// The initialisation rule (finite activations through 32 layers in bf16, checked in the tests):
//   norm weights 1; biases 0;
//   the residual-stream outputs of every block (o_proj, down_proj; the tower's out_proj, fc2):
//     N(0, 0.02 / sqrt(2 · layers of that tower)) (GPT-2's scaled initialisation);
//   every other tensor (embeddings, q/k/v, gate/up, fc1, projector, lm_head): N(0, 0.02).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>
#include <vector>

#include "common/output_policy.h"
#include "model/config.h"

namespace motif::weights {

struct ReleaseTensor {
  std::string name;  // as written (llava-hf canonical name)
  std::vector<int64_t> shape;
};

// The tensors of a llava-hf release of `config`, in the model's registration order.
std::vector<ReleaseTensor> release_tensors(const model::LlavaConfig& config);

// The config a llava-hf release of `config` carries (vocabulary rule above).
model::LlavaConfig llava_hf_release_config(model::LlavaConfig config);

// N(0, std) for a tensor by the rule above; 0 for tensors that are constant (norms, biases).
double init_std(const std::string& name, const model::LlavaConfig& config);

// One tensor's initial values (fp32 drawn, then cast to `dtype`).
at::Tensor init_tensor(const ReleaseTensor& tensor, const model::LlavaConfig& config, uint64_t seed,
                       c10::ScalarType dtype);

enum class ReleaseLayout { kLlavaHf, kOriginal };

// "llava-hf" / "original"; anything else is a ConfigError naming `where`.
ReleaseLayout parse_release_layout(const std::string& text, const std::string& where);

struct RandomCheckpointOptions {
  c10::ScalarType dtype = at::kBFloat16;
  uint64_t seed = 0;
  uint64_t shard_bytes = 5'000'000'000;  // HF's "5GB"
  ReleaseLayout layout = ReleaseLayout::kLlavaHf;
};

inline constexpr const char* kSeparateVisionFile = "clip-vision/model.safetensors";  // original layout

struct RandomCheckpointSummary {
  std::vector<std::string> files;  // file names relative to DIR, shards in order (then the CLIP file)
  int64_t tensors = 0;
  int64_t parameters = 0;
  uint64_t bytes = 0;  // tensor data (the index's total_size)
};

// Writes the checkpoint by the output policy (out.kind kCheckpoint: temporary folder, marker,
// atomic swap), logging each shard with its throughput and the ETA.
RandomCheckpointSummary write_random_checkpoint(const model::LlavaConfig& config, const OutputTarget& out,
                                                const RandomCheckpointOptions& options);

}  // namespace motif::weights
