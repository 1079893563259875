# GEMM engines and thread policy, vector math, the fused-or-reference switch, and the fused
# autograd Functions with the references they must equal. The first torch library: it owns the
# shared <torch/torch.h> precompiled header.
motif_library(motif_kernels
  SRCS fused_or_reference.cpp threads.cpp blas_threads.cpp blas_gemm.cpp batch_invariant.cpp fp32_gemm.cpp gemm_profile.cpp vector_math.cpp
       tensor_checks.cpp linear_function.cpp rms_norm.cpp rope.cpp silu_mul.cpp dropout.cpp attention.cpp shared_input_product.cpp
  DEPS motif_common ${TORCH_LIBRARIES} fmt::fmt ${CMAKE_DL_LIBS})
