motif_library(motif_model
  SRCS
    safetensors.cpp tensor_source.cpp weight_names.cpp weight_loader.cpp config.cpp
    module_util.cpp linear.cpp shared_input_linears.cpp silu_mul.cpp norms.cpp rotary.cpp gradient_checkpoint.cpp
    attention.cpp llama.cpp clip_vision.cpp projector.cpp image_merge.cpp llava.cpp shared_prefix.cpp checkpoint.cpp vision_hash.cpp
  DEPS motif_common ${TORCH_LIBRARIES} fmt::fmt nlohmann_json::nlohmann_json yaml-cpp)
