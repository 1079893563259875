#include "kernels/fused_or_reference.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/error.h"
#include "kernels/threads.h"

namespace motif {
namespace {
KernelSet g_kernels;
constexpr size_t kCount = static_cast<size_t>(Kernel::count);
}  // namespace

void set_kernels(const KernelSet& k) {
  g_kernels = k;
  reapply_thread_policy();  // the ATen/OpenBLAS split depends on whether oneDNN runs the products
}
const KernelSet& active_kernels() { return g_kernels; }

const char* kernel_name(Kernel k) {
  switch (k) {
    case Kernel::rms_norm: return "rms_norm";
    case Kernel::rope: return "rope";
    case Kernel::lora_add: return "lora_add";
    case Kernel::grouped_attention: return "grouped_attention";
    case Kernel::causal_blocks: return "causal_blocks";
    case Kernel::vision_attention: return "vision_attention";
    case Kernel::softmax: return "softmax";
    case Kernel::silu_mul: return "silu_mul";
    case Kernel::shared_input_linears: return "shared_input_linears";
    case Kernel::small_gemm_threads: return "small_gemm_threads";
    case Kernel::onednn_gemm: return "onednn_gemm";
    case Kernel::bf16_gemm: return "bf16_gemm";
    case Kernel::count: break;
  }
  return "?";
}

std::vector<std::string> kernel_names() {
  std::vector<std::string> names;
  for (size_t i = 0; i < kCount; ++i) names.emplace_back(kernel_name(static_cast<Kernel>(i)));
  return names;
}

Kernel kernel_from_name(const std::string& name) {
  for (size_t i = 0; i < kCount; ++i) {
    if (name == kernel_name(static_cast<Kernel>(i))) return static_cast<Kernel>(i);
  }
  throw ConfigError(fmt::format("unknown kernel '{}' (known: {})", name, fmt::join(kernel_names(), ", ")));
}

std::string KernelSet::label() const {
  if (reference.none()) return "fused";
  if (reference.all()) return "reference";
  std::vector<std::string> off;
  for (size_t i = 0; i < kCount; ++i) {
    if (reference.test(i)) off.emplace_back(kernel_name(static_cast<Kernel>(i)));
  }
  return fmt::format("without {}", fmt::join(off, ", "));
}

}  // namespace motif
