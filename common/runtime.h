// Process-wide runtime settings: intra-op threads from the core count (LibTorch defaults to 1
// here), and a note when OpenBLAS would be the slow reference BLAS.
#pragma once

namespace motif {

// threads <= 0 means "all cores" (std::thread::hardware_concurrency, or MOTIF_THREADS if set).
void configure_threads(int threads);

int configured_threads();

}  // namespace motif
