motif_library(motif_common
  SRCS error.cpp log.cpp atomic_file.cpp runtime.cpp blas_threads.cpp blas_gemm.cpp fp32_gemm.cpp gemm_profile.cpp kernels.cpp vector_math.cpp yaml_reader.cpp
  DEPS ${TORCH_LIBRARIES} fmt::fmt yaml-cpp ${CMAKE_DL_LIBS})
target_include_directories(motif_common PUBLIC ${CMAKE_BINARY_DIR}/generated)
