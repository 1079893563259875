// Which implementation the model's hot spots use: MotIF's fused kernels (default) or the plain
// ATen compositions they replace (RMSNorm, RoPE, the LoRA branch, grouped prefix attention, and
// the one-thread scope for small GEMMs). The reference set exists to measure the fused one against
// in one process (`motif bench --with-reference-kernels`) and to test it; results agree to float
// rounding (bit for bit where the kernel's header says so).
#pragma once

namespace motif {

enum class Kernels { fused, reference };

void set_kernels(Kernels k);
Kernels kernels();
inline bool fused_kernels() { return kernels() == Kernels::fused; }

}  // namespace motif
