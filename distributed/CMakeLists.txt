# Data-parallel plumbing: the world from torchrun's variables, the ProcessGroup interface and its
# c10d Gloo backend (libgloo-dev's headers), and `motif launch`'s worker launcher.
motif_library(motif_distributed
  SRCS world.cpp launcher.cpp gloo_process_group.cpp
  DEPS motif_common ${TORCH_LIBRARIES} fmt::fmt)
motif_torch_free(world.cpp launcher.cpp)
