motif_library(motif_common
  SRCS error.cpp log.cpp atomic_file.cpp runtime.cpp
  DEPS ${TORCH_LIBRARIES} fmt::fmt)
target_include_directories(motif_common PUBLIC ${CMAKE_BINARY_DIR}/generated)
