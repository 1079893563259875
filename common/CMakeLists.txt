motif_library(motif_common
  SRCS error.cpp log.cpp atomic_file.cpp runtime.cpp
  DEPS ${TORCH_LIBRARIES} fmt::fmt)
