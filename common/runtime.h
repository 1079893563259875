// Process-wide runtime settings: intra-op threads from the core count (LibTorch defaults to 1
// here), and a note when OpenBLAS would be the slow reference BLAS.
#pragma once

namespace motif {

// threads <= 0 means "all cores" (std::thread::hardware_concurrency, or MOTIF_THREADS if set).
void configure_threads(int threads);

int configured_threads();

// LibTorch's OpenMP pool and OpenBLAS's pthread pool share the cores; with OpenMP's default
// (active) waiting, idle OpenMP threads spin while OpenBLAS runs a GEMM and vice versa. Measured on
// `motif bench --config configs/bench/medium-336.yaml`: 2.2x slower scoring, 2.6x slower training.
// libgomp reads OMP_WAIT_POLICY once, at load time, so this sets OMP_WAIT_POLICY=PASSIVE and
// re-executes the program (/proc/self/exe) when the variable is unset; a user's own value is kept.
// Call first thing in main().
void reexec_with_passive_openmp_waiting(char** argv);

}  // namespace motif
