motif_library(motif_model
  SRCS safetensors.cpp
  DEPS motif_common ${TORCH_LIBRARIES} fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
