include(GoogleTest)
add_library(motif_test_pch OBJECT support/test_pch.cpp)
# The same flags as every test target (motif_warnings: -Wpedantic changes a predefined macro).
target_link_libraries(motif_test_pch PRIVATE motif_common GTest::gtest GTest::gmock ${TORCH_LIBRARIES} motif_warnings)
motif_test_code(motif_test_pch)
add_library(motif_test_support STATIC support/test_support.cpp)
target_include_directories(motif_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motif_test_support PUBLIC motif_common GTest::gtest GTest::gmock ${TORCH_LIBRARIES} PRIVATE motif_warnings)
target_compile_definitions(motif_test_support PRIVATE
  MOTIF_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  MOTIF_BINARY_PATH="$<TARGET_FILE:motif>")
add_dependencies(motif_test_support motif)
motif_test_code(motif_test_support)

motif_test(model_tests
  SRCS model/safetensors_test.cpp model/llava_parity_test.cpp model/weight_loader_test.cpp
       model/cli_test.cpp model/shared_prefix_test.cpp model/fused_ops_test.cpp model/vector_kernels_test.cpp
       model/bf16_gemm_test.cpp
  DEPS motif_model motif_lora)

motif_test(data_tests
  SRCS data/tokenizer_test.cpp data/prompt_test.cpp data/image_preprocess_test.cpp data/cli_data_test.cpp
       data/model_embedders_test.cpp
  DEPS motif_data motif_model nlohmann_json::nlohmann_json)
set(MOTIF_DATASET_TEST_SRCS
  data/representation_test.cpp
  data/negatives_test.cpp
  data/shards_test.cpp
  data/manifest_test.cpp)
motif_test(dataset_tests
  SRCS ${MOTIF_DATASET_TEST_SRCS}
  DEPS motif_dataset)
set_source_files_properties(${MOTIF_DATASET_TEST_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
set(MOTIF_METRICS_TEST_SRCS
  train/metrics_test.cpp
  train/report_test.cpp
  train/plot_test.cpp)
set_source_files_properties(${MOTIF_METRICS_TEST_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
motif_test(metrics_tests
  SRCS ${MOTIF_METRICS_TEST_SRCS}
  DEPS motif_train_metrics)

motif_test(lora_tests
  SRCS lora/lora_config_test.cpp lora/lora_golden_test.cpp lora/adapter_io_test.cpp
       lora/cli_lora_test.cpp lora/gradient_checkpoint_test.cpp
  DEPS motif_lora motif_model)

motif_test(train_tests
  SRCS train/schedule_test.cpp train/train_config_test.cpp train/trainer_test.cpp train/group_batch_test.cpp
       train/detector_test.cpp train/feature_cache_test.cpp train/demo_pipeline_test.cpp
       train/step_flops_test.cpp train/shipped_configs_test.cpp
  DEPS motif_train)

motif_test(cli_tests
  SRCS cli/detector_cli_test.cpp cli/bench_cli_test.cpp
  DEPS motif_train motif_dataset nlohmann_json::nlohmann_json)

set(MOTIF_SWEEP_TEST_SRCS train/robot_subsets_test.cpp train/sweep_config_test.cpp)
set_source_files_properties(${MOTIF_SWEEP_TEST_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
motif_test(sweep_tests
  SRCS ${MOTIF_SWEEP_TEST_SRCS} train/sweep_test.cpp
  DEPS motif_train)
