// Which implementation each of the model's hot spots uses: MotIF's fused kernel (default) or the
// plain ATen composition it replaces. The reference versions exist to measure each fused kernel
// against in one process (`motif bench --with-reference-kernels`, `--without-kernel NAME`) and to
// test it; results agree to float rounding (bit for bit where the kernel's header says so).
#pragma once

#include <bitset>
#include <initializer_list>
#include <string>
#include <vector>

namespace motif {

enum class Kernel {
  rms_norm,            // model/norms.cpp: one pass per row each way
  rope,                // model/rotary.cpp: rope_rows on the projection's layout
  lora_add,            // lora/lora_linear.cpp: the branch accumulated into the base output
  grouped_attention,   // model/attention.cpp: shared-prefix groups' attention as one Function
  causal_blocks,       // model/attention.cpp: causal self-attention skipping masked key blocks
  vision_attention,    // model/attention.cpp: the CLIP tower's attention on raw GEMMs (the causal kernel, one block)
  softmax,             // model/attention.cpp: the attention kernels' mask and softmax, one AVX-512 or AVX2 pass per row
  silu_mul,            // kernels/silu_mul.h: the MLP's silu(gate)·up as one Function, one pass each way
  shared_input_linears,  // model/shared_input_linears.h: q,k,v and gate,up (and their LoRA) as one product
  small_gemm_threads,  // kernels/blas_threads.h: small GEMMs one thread each, side by side (both engines)
  onednn_gemm,         // kernels/blas_gemm.h, kernels/fp32_gemm.h: fp32 products on oneDNN (else at::mm / BLAS)
  bf16_gemm,           // kernels/fp32_gemm.h: bf16 weights x fp32 activations, fp32 accumulation: oneDNN's gemm_bf16bf16f32, or widened to fp32 where the CPU lacks it (else at::mm in bf16)
  count
};

// The kernels set to their reference composition (empty: all fused).
struct KernelSet {
  std::bitset<static_cast<size_t>(Kernel::count)> reference;
  static KernelSet all_fused() { return {}; }
  static KernelSet all_reference() { return {decltype(reference)().set()}; }
  static KernelSet without(std::initializer_list<Kernel> ks) {
    KernelSet s;
    for (const Kernel k : ks) s.reference.set(static_cast<size_t>(k));
    return s;
  }
  static KernelSet without(Kernel k) { return without({k}); }
  bool fused(Kernel k) const { return !reference.test(static_cast<size_t>(k)); }
  // "fused", "reference", or "without rope, lora_add"
  std::string label() const;
};

void set_kernels(const KernelSet& k);
const KernelSet& active_kernels();
inline bool fused(Kernel k) { return active_kernels().fused(k); }

// The kernel set for a scope (tests, bench variants), restored after.
class ScopedKernels {
 public:
  explicit ScopedKernels(const KernelSet& k) : previous_(active_kernels()) { set_kernels(k); }
  ~ScopedKernels() { set_kernels(previous_); }
  ScopedKernels(const ScopedKernels&) = delete;
  ScopedKernels& operator=(const ScopedKernels&) = delete;

 private:
  KernelSet previous_;
};

const char* kernel_name(Kernel k);
std::vector<std::string> kernel_names();
// Throws motif::Error naming the known kernels.
Kernel kernel_from_name(const std::string& name);

}  // namespace motif
