#include "kernels/shared_input_product.h"

#include <torch/torch.h>

#include "kernels/fp32_gemm.h"

namespace motif::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Column offsets of consecutive blocks of the given widths.
std::vector<int64_t> offsets_of(const std::vector<int64_t>& widths) {
  std::vector<int64_t> out{0};
  for (const int64_t w : widths) out.push_back(out.back() + w);
  return out;
}

// [A_1; …; A_n]ᵀ as a row-major [in, Σ r] matrix, so that x·[A]ᵀ is a plain product: oneDNN's fp32
// GEMM runs a narrow transposed right operand at ~70% of the speed of a row-major one
// ([1625, 4096]·[4096, 384]: 281 against 403 GFLOP/s). Concatenated, then transposed: copying each
// A_iᵀ into its column block of one [in, Σ r] buffer (strided writes) measured slower than the two copies.
at::Tensor transposed_rows(at::TensorList lora_a) {
  return at::cat(lora_a).t().contiguous();  // [Σ r, in] -> [in, Σ r]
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
      t = fp32_mm(x, transposed_rows(lora_a));                                     // [N, Σ r] = x·[A]ᵀ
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

}  // namespace

std::vector<at::Tensor> shared_input_product(const at::Tensor& x, const at::Tensor& all_weights,
                                             const std::vector<at::Tensor>& weights,
                                             const std::vector<at::Tensor>& lora_a,
                                             const std::vector<at::Tensor>& lora_b,
                                             const std::vector<double>& scalings) {
  // As TensorLists, so that autograd tracks every element (a std::vector would be one opaque argument).
  return SharedInputLinearsFunction::apply(x, all_weights, at::TensorList(weights), at::TensorList(lora_a),
                                           at::TensorList(lora_b), scalings);
}

}  // namespace motif::kernels
