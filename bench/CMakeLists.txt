# `motif bench`: training and scoring steps timed against the GEMM peak measured in the same run.
motif_library(motif_bench
  SRCS bench_config.cpp bench.cpp step_flops.cpp gemm_peak.cpp op_profile.cpp
  DEPS motif_train motif_kernels motif_common)
motif_torch_free(step_flops.cpp)
