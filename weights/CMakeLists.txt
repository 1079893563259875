# Weight I/O: safetensors, tensor sources, checkpoint layouts' names, the strict loader,
# project checkpoints, the vision-weights hash.
motif_library(motif_weights
  SRCS safetensors_header.cpp shard_index.cpp safetensors.cpp tensor_source.cpp weight_names.cpp weight_loader.cpp checkpoint.cpp
       random_checkpoint.cpp vision_hash.cpp
  DEPS motif_model motif_common ${TORCH_LIBRARIES} fmt::fmt nlohmann_json::nlohmann_json)
motif_torch_free(safetensors_header.cpp shard_index.cpp)  # no LibTorch: also built alone by the fuzz targets (tests/fuzz)
