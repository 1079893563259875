#include "model/shared_input_linears.h"

#include <torch/torch.h>

#include "common/blas_gemm.h"
#include "common/error.h"
#include "common/fp32_gemm.h"
#include "common/kernels.h"

namespace motif::model {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Column offsets of consecutive blocks of the given widths.
std::vector<int64_t> offsets_of(const std::vector<int64_t>& widths) {
  std::vector<int64_t> out{0};
  for (const int64_t w : widths) out.push_back(out.back() + w);
  return out;
}

struct SharedInputLinearsFunction : public torch::autograd::Function<SharedInputLinearsFunction> {
  // x [N, in]; weights W_i [out_i, in]; lora_a A_i [r_i, in] and lora_b B_i [out_i, r_i] for every
  // linear or for none -> Y_i [N, out_i], column views of one [N, Σ out_i] buffer.
  // all_weights: [W_1; …; W_n] [Σ out, in], the weights' packed buffer (packed_weights).
  static variable_list forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& all_weights,
                               at::TensorList weights, at::TensorList lora_a, at::TensorList lora_b,
                               std::vector<double> scalings) {
    const int64_t n = x.size(0), count = static_cast<int64_t>(weights.size());
    std::vector<int64_t> outs, ranks;
    for (const auto& w : weights) outs.push_back(w.size(0));
    for (const auto& a : lora_a) ranks.push_back(a.size(0));
    const auto col = offsets_of(outs), rank_col = offsets_of(ranks);
    auto y = at::empty({n, col.back()}, x.options());                              // [N, Σ out]
    fp32_mm_out(y, x, all_weights.t(), 1.0f, 0.0f);                               // x·[W]ᵀ
    at::Tensor t = at::empty({0}, x.options());
    if (!lora_a.empty()) {
      t = fp32_mm(x, at::cat(lora_a).t());                                         // [N, Σ r] = x·[A]ᵀ
      for (int64_t i = 0; i < count; ++i) {                                        // Y_i += s_i·T_i·B_iᵀ
        fp32_mm_out(y.narrow(1, col[i], outs[i]), t.narrow(1, rank_col[i], ranks[i]), lora_b[i].t(),
                    static_cast<float>(scalings[i]), 1.0f);
      }
    }
    variable_list saved{x, t};
    saved.insert(saved.end(), weights.begin(), weights.end());
    saved.insert(saved.end(), lora_a.begin(), lora_a.end());
    saved.insert(saved.end(), lora_b.begin(), lora_b.end());
    ctx->save_for_backward(saved);
    ctx->saved_data["count"] = count;
    ctx->saved_data["lora"] = !lora_a.empty();
    ctx->saved_data["scalings"] = scalings;
    variable_list parts;
    for (int64_t i = 0; i < count; ++i) parts.push_back(y.narrow(1, col[i], outs[i]));
    return parts;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const int64_t count = ctx->saved_data["count"].toInt();
    const bool lora = ctx->saved_data["lora"].toBool();
    const auto scalings = ctx->saved_data["scalings"].toDoubleVector();
    const auto &x = saved[0], &t = saved[1];
    auto weight = [&](int64_t i) -> const at::Tensor& { return saved[2 + i]; };
    auto lora_a = [&](int64_t i) -> const at::Tensor& { return saved[2 + count + i]; };
    auto lora_b = [&](int64_t i) -> const at::Tensor& { return saved[2 + 2 * count + i]; };
    // dX = Σ dY_i·W_i (+ dT·[A]), accumulated in the GEMMs; an undefined dY_i contributes nothing.
    auto dx = at::empty_like(x);
    float beta = 0.0f;
    for (int64_t i = 0; i < count; ++i) {
      if (!grads[i].defined()) continue;
      fp32_mm_out(dx, grads[i], weight(i), 1.0f, beta);
      beta = 1.0f;
    }
    variable_list da(count), db(count);
    if (lora) {
      std::vector<int64_t> ranks;
      for (int64_t i = 0; i < count; ++i) ranks.push_back(lora_a(i).size(0));
      const auto rank_col = offsets_of(ranks);
      auto dt = at::empty({x.size(0), rank_col.back()}, x.options());             // [N, Σ r]
      for (int64_t i = 0; i < count; ++i) {
        auto dt_i = dt.narrow(1, rank_col[i], ranks[i]);
        const float s = static_cast<float>(scalings[i]);
        if (!grads[i].defined()) {
          dt_i.zero_();
          db[i] = at::zeros_like(lora_b(i));
          continue;
        }
        fp32_mm_out(dt_i, grads[i], lora_b(i), s, 0.0f);                           // s_i·dY_i·B_i
        db[i] = fp32_mm(grads[i].t(), t.narrow(1, rank_col[i], ranks[i]), s);      // s_i·dY_iᵀ·T_i
      }
      std::vector<at::Tensor> as;
      for (int64_t i = 0; i < count; ++i) as.push_back(lora_a(i));
      fp32_mm_out(dx, dt, at::cat(as), 1.0f, beta);                                // += dT·[A]
      const auto dall = fp32_mm(dt.t(), x);                                         // [Σ r, in]
      for (int64_t i = 0; i < count; ++i) da[i] = dall.narrow(0, rank_col[i], ranks[i]);
    }
    if (beta == 0.0f && !lora) dx.zero_();  // no gradient reached any output
    variable_list out{dx, at::Tensor()};                       // frozen: no gradient for [W]
    for (int64_t i = 0; i < count; ++i) out.emplace_back();  // nor for the W_i
    if (lora) {
      out.insert(out.end(), da.begin(), da.end());
      out.insert(out.end(), db.begin(), db.end());
    }
    out.emplace_back();  // scalings
    return out;
  }
};

// The linears' weights as one [Σ out, in] matrix, without a copy when they are consecutive row
// blocks of one buffer. Otherwise they are packed now: one buffer, each weight set to its block
// (set_data; their own storages are freed, so memory does not grow), and later calls find them
// packed. A weight replaced afterwards (a checkpoint load, a dtype change) gets packed again.
at::Tensor packed_weights(const std::vector<LinearImpl*>& linears) {
  const auto& first = linears[0]->weight;
  const int64_t in = first.size(1);
  int64_t rows = 0;
  bool packed = true;
  for (auto* l : linears) {
    const auto& w = l->weight;
    packed = packed && w.is_contiguous() && w.storage().is_alias_of(first.storage()) &&
             w.storage_offset() == first.storage_offset() + rows * in;
    rows += w.size(0);
  }
  if (packed) return first.as_strided({rows, in}, {in, 1});
  c10::InferenceMode normal_tensors(false);  // parameters must not become inference tensors
  at::NoGradGuard no_grad;
  std::vector<at::Tensor> weights;
  for (auto* l : linears) weights.push_back(l->weight);
  auto all = at::cat(weights);                                                    // [Σ out, in]
  int64_t row = 0;
  for (auto* l : linears) {
    l->weight.set_data(all.narrow(0, row, l->out_features));
    row += l->out_features;
  }
  return all;
}

}  // namespace

std::vector<at::Tensor> shared_input_linears(const std::vector<LinearImpl*>& linears, const at::Tensor& x) {
  MOTIF_CHECK(!linears.empty(), "shared_input_linears: no linears");
  const int64_t in = linears[0]->in_features;
  bool fused_path = fused(Kernel::shared_input_linears) && onednn_sgemm() && x.scalar_type() == at::kFloat;
  std::vector<at::Tensor> lora_a, lora_b;
  std::vector<double> scalings;
  for (auto* l : linears) {
    MOTIF_CHECK(l->in_features == in, "shared_input_linears: in_features {} != {}", l->in_features, in);
    const auto dtype = l->weight.scalar_type();
    fused_path = fused_path && (dtype == at::kFloat || (dtype == at::kBFloat16 && bf16_gemm_kernel())) &&
                 dtype == linears[0]->weight.scalar_type() && !l->weight.requires_grad() && !l->bias.defined();
    if (l->delta()) {
      const auto factors = l->delta()->low_rank();
      if (!factors) {
        fused_path = false;
      } else {
        lora_a.push_back(factors->a), lora_b.push_back(factors->b), scalings.push_back(factors->scaling);
      }
    }
  }
  // Deltas on every linear or on none.
  fused_path = fused_path && (lora_a.empty() || lora_a.size() == linears.size());
  if (!fused_path) {
    std::vector<at::Tensor> out;
    for (auto* l : linears) out.push_back(l->forward(x));
    return out;
  }
  const auto rows = x.reshape({-1, in});
  const auto all_weights = packed_weights(linears);
  std::vector<at::Tensor> weights;
  for (auto* l : linears) weights.push_back(l->weight);  // the packed blocks
  // As TensorLists, so that autograd tracks every element (a std::vector would be one opaque argument).
  auto parts = SharedInputLinearsFunction::apply(rows, all_weights, at::TensorList(weights), at::TensorList(lora_a),
                                                 at::TensorList(lora_b), scalings);
  for (size_t i = 0; i < parts.size(); ++i) {
    auto shape = x.sizes().vec();
    shape.back() = linears[i]->out_features;
    parts[i] = parts[i].view(shape);
  }
  return parts;
}

}  // namespace motif::model
