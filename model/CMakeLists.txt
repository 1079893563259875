# The architecture (transformers' modeling_llava / modeling_llama / modeling_clip).
motif_library(motif_model
  SRCS config.cpp module_util.cpp linear.cpp shared_input_linears.cpp norms.cpp rotary.cpp attention.cpp
       gradient_checkpoint.cpp llama.cpp clip_vision.cpp projector.cpp image_merge.cpp llava.cpp
       two_part_decoder.cpp shared_prefix.cpp
  DEPS motif_kernels motif_common ${TORCH_LIBRARIES} fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
