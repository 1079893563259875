#include "common/kernels.h"

namespace motif {
namespace {
Kernels g_kernels = Kernels::fused;
}

void set_kernels(Kernels k) { g_kernels = k; }
Kernels kernels() { return g_kernels; }

}  // namespace motif
