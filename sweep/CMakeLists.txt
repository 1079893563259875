# Ablation sweeps: co-training cells (robot subsets, with and without human data) and motion
# representations, each cell a training run, one report.
set(MOTIF_SWEEP_TORCH_FREE_SRCS robot_subsets.cpp sweep_config.cpp sweep_report.cpp)
motif_library(motif_sweep
  SRCS ${MOTIF_SWEEP_TORCH_FREE_SRCS} sweep.cpp
  DEPS motif_eval motif_train motif_data motif_common nlohmann_json::nlohmann_json yaml-cpp)
motif_torch_free(${MOTIF_SWEEP_TORCH_FREE_SRCS})
