include(${CMAKE_CURRENT_LIST_DIR}/metrics.cmake)
motif_library(motif_train
  SRCS train_config.cpp schedule.cpp batch.cpp group_batch.cpp feature_cache.cpp cache_features.cpp detector.cpp
       session.cpp trainer.cpp evaluation.cpp step_flops.cpp gemm_peak.cpp op_profile.cpp bench.cpp
       robot_subsets.cpp sweep_config.cpp sweep_report.cpp sweep.cpp
  DEPS motif_train_metrics motif_lora motif_dataset motif_data motif_model motif_common
       nlohmann_json::nlohmann_json yaml-cpp)
set_source_files_properties(train_config.cpp schedule.cpp step_flops.cpp robot_subsets.cpp sweep_config.cpp
                            sweep_report.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
