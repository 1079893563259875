#include "bench/step_flops.h"

namespace motif::bench {
namespace {

struct Tally {
  double fwd = 0, bwd = 0;
};

// y = x·Wᵀ over m rows, W [out, in], with an optional LoRA of rank r.
void linear(Tally& t, double m, double in, double out, const StepShape& s, bool with_lora) {
  const double base = 2 * m * in * out;
  t.fwd += base;
  if (s.backward) t.bwd += base * (s.language_model_trainable ? 2 : 1);  // dX (+ dW)
  if (with_lora && s.lora_rank > 0) {
    const double lora = 2 * m * s.lora_rank * (in + out);
    t.fwd += lora;
    if (s.backward) t.bwd += 2 * lora;  // dA, dB, dX
  }
}

// One decoder layer over `batch` rows of `tokens` tokens: keys/values for every token; queries,
// o_proj and the MLP for `queries` tokens per row (all of them, or 1 in the answer-only last
// layer), `pairs` query-key scores per row. kv_only: the prefix's last layer (keys and values only).
void decoder_layer(Tally& t, const model::LlamaConfig& c, double batch, double tokens, double queries,
                   double pairs, const StepShape& s, bool kv_only) {
  const double d = static_cast<double>(c.hidden_size);
  const double kv = static_cast<double>(c.num_key_value_heads * c.head_dim());
  linear(t, batch * tokens, d, kv, s, true);  // k
  linear(t, batch * tokens, d, kv, s, true);  // v
  if (kv_only) return;
  const double m = batch * queries;
  linear(t, m, d, d, s, true);   // q
  linear(t, m, d, d, s, true);   // o
  const double f = static_cast<double>(c.intermediate_size);
  linear(t, m, d, f, s, true);   // gate
  linear(t, m, d, f, s, true);   // up
  linear(t, m, f, d, s, true);   // down
  const double attention = 2 * 2 * batch * pairs * d;  // QKᵀ and PV over all heads
  t.fwd += attention;
  if (s.backward) t.bwd += 2 * attention;
}

}  // namespace

double causal_score_pairs(int64_t t, int64_t blocks) {
  if (blocks <= 1) return static_cast<double>(t) * static_cast<double>(t);
  double pairs = 0;
  for (int64_t i = 0; i < blocks; ++i) {  // rows [t·i/blocks, t·(i+1)/blocks), keys up to the last
    const int64_t begin = t * i / blocks, end = t * (i + 1) / blocks;
    pairs += static_cast<double>(end - begin) * static_cast<double>(end);
  }
  return pairs;
}

StepFlops count_step_flops(const model::LlavaConfig& config, const StepShape& s) {
  StepFlops out;
  const auto& v = config.vision;
  const double patches = static_cast<double>(config.image_tokens());
  const double dv = static_cast<double>(v.hidden_size), fv = static_cast<double>(v.intermediate_size);
  const double tokens = patches + 1;  // + CLS
  const double per_image_layer = 2 * tokens * (4 * dv * dv + 2 * dv * fv) + 2 * 2 * tokens * tokens * dv;
  const double patch_embed = 2 * patches * 3.0 * static_cast<double>(v.patch_size * v.patch_size) * dv;
  out.vision = static_cast<double>(s.images) *
               (patch_embed + per_image_layer * static_cast<double>(config.vision_layers_used()));

  Tally t;
  // Projector: linear_1 [D, Dv], GELU, linear_2 [D, D]; both trainable, its input is not.
  const double d = static_cast<double>(config.text.hidden_size);
  const double img_rows = static_cast<double>(s.images) * patches;
  t.fwd += 2 * img_rows * (dv * d + d * d);
  if (s.backward) t.bwd += 2 * img_rows * dv * d + 2 * 2 * img_rows * d * d;

  const auto& c = config.text;
  Tally layer;
  if (s.shared_prefix) {
    const double g = static_cast<double>(s.groups), p = static_cast<double>(s.prefix);
    const double r = static_cast<double>(s.rows), lc = static_cast<double>(s.continuation);
    for (int64_t i = 0; i < c.num_hidden_layers; ++i) {
      const bool last = i + 1 == c.num_hidden_layers;
      decoder_layer(layer, c, g, p, p, causal_score_pairs(s.prefix, s.causal_blocks), s, last);
      decoder_layer(layer, c, r, lc, last ? 1 : lc, (last ? 1 : lc) * (p + lc), s, false);
    }
  } else {
    const double r = static_cast<double>(s.rows), l = static_cast<double>(s.sequence);
    for (int64_t i = 0; i < c.num_hidden_layers; ++i) {
      const bool last = i + 1 == c.num_hidden_layers;  // answer-only: one query against all keys
      decoder_layer(layer, c, r, l, last ? 1 : l, last ? l : causal_score_pairs(s.sequence, s.causal_blocks), s,
                    false);
    }
  }
  t.fwd += layer.fwd;
  t.bwd += layer.bwd;
  if (s.backward && s.recompute_layers) t.bwd += layer.fwd;  // checkpointed layers run forward again
  // Answer-only head: lm_head on one row per prompt.
  Tally head;
  StepShape frozen = s;
  frozen.lora_rank = 0;
  linear(head, static_cast<double>(s.rows), d, static_cast<double>(c.vocab_size), frozen, false);
  t.fwd += head.fwd;
  t.bwd += head.bwd;
  out.forward = t.fwd;
  out.backward = t.bwd;
  return out;
}

}  // namespace motif::bench
