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
  MOTIF_BINARY_PATH="$<TARGET_FILE:motif>"
  MOTIF_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(motif_test_support motif)
motif_test_code(motif_test_support)

# One binary per room; tests/<room>/ holds the tests of <room>/ (tests/cli/ the subcommands).
set(MOTIF_COMMON_TEST_SRCS common/hashing_test.cpp common/install_paths_test.cpp common/output_policy_test.cpp common/staged_files_test.cpp common/byte_size_test.cpp common/memory_usage_test.cpp)
motif_torch_free(${MOTIF_COMMON_TEST_SRCS})
motif_test(common_tests SRCS ${MOTIF_COMMON_TEST_SRCS} DEPS motif_common)

motif_test(kernels_tests
  SRCS kernels/fused_ops_test.cpp kernels/vector_kernels_test.cpp kernels/bf16_gemm_test.cpp kernels/dropout_test.cpp kernels/batch_invariant_test.cpp
  DEPS motif_kernels motif_model motif_weights motif_lora)

motif_test(model_tests
  SRCS model/llava_parity_test.cpp model/shared_prefix_test.cpp model/gradient_checkpoint_test.cpp
       model/llama_mlp_test.cpp
  DEPS motif_model motif_weights motif_lora)

motif_test(weights_tests
  SRCS weights/safetensors_test.cpp weights/weight_loader_test.cpp weights/random_checkpoint_test.cpp
       weights/mapped_pages_test.cpp
  DEPS motif_weights motif_model)

motif_test(lora_tests
  SRCS lora/lora_config_test.cpp lora/lora_golden_test.cpp lora/adapter_io_test.cpp lora/bf16_branch_test.cpp
       lora/bf16_products_test.cpp
  DEPS motif_lora motif_weights motif_model)

motif_test(processor_tests
  SRCS processor/tokenizer_test.cpp processor/prompt_test.cpp processor/image_preprocess_test.cpp
  DEPS motif_processor motif_weights nlohmann_json::nlohmann_json opencv_imgcodecs)

set(MOTIF_DATA_TEST_SRCS data/representation_test.cpp data/negatives_test.cpp data/shards_test.cpp data/manifest_test.cpp
    data/llava_files_test.cpp)
motif_torch_free(${MOTIF_DATA_TEST_SRCS})
motif_test(data_tests
  SRCS ${MOTIF_DATA_TEST_SRCS} data/model_embedders_test.cpp
  DEPS motif_data motif_weights)

motif_test(train_tests
  SRCS train/schedule_test.cpp train/train_config_test.cpp train/trainer_test.cpp train/group_batch_test.cpp
       train/feature_cache_test.cpp train/step_test.cpp train/frozen_weights_test.cpp
  DEPS motif_eval motif_train)

set(MOTIF_EVAL_TEST_SRCS eval/metrics_test.cpp eval/report_test.cpp eval/plot_test.cpp eval/ranking_test.cpp)
motif_torch_free(${MOTIF_EVAL_TEST_SRCS})
motif_test(eval_tests
  SRCS ${MOTIF_EVAL_TEST_SRCS} eval/detector_test.cpp
  DEPS motif_eval motif_train)

set(MOTIF_SWEEP_TEST_SRCS sweep/robot_subsets_test.cpp sweep/sweep_config_test.cpp)
motif_torch_free(${MOTIF_SWEEP_TEST_SRCS})
motif_test(sweep_tests
  SRCS ${MOTIF_SWEEP_TEST_SRCS} sweep/sweep_test.cpp
  DEPS motif_sweep)

set(MOTIF_SERVE_TEST_SRCS serve/requests_test.cpp)
motif_torch_free(${MOTIF_SERVE_TEST_SRCS})
motif_test(serve_tests
  SRCS ${MOTIF_SERVE_TEST_SRCS} serve/scoring_queue_test.cpp serve/batching_test.cpp
  DEPS motif_serve motif_eval motif_train)

motif_test(bench_tests
  SRCS bench/step_flops_test.cpp bench/bench_config_test.cpp bench/bench_cli_test.cpp
  DEPS motif_bench motif_data nlohmann_json::nlohmann_json)

# configs/: every shipped YAML through the loader of its kind (run, model preset, sweep, bench).
motif_test(configs_tests
  SRCS configs/shipped_configs_test.cpp
  DEPS motif_sweep motif_bench)

motif_test(distributed_tests
  SRCS distributed/data_parallel_test.cpp distributed/launcher_test.cpp
  DEPS motif_distributed motif_weights nlohmann_json::nlohmann_json)

motif_test(cli_tests
  SRCS cli/model_cli_test.cpp cli/data_cli_test.cpp cli/lora_cli_test.cpp cli/detector_cli_test.cpp
       cli/demo_pipeline_test.cpp cli/install_test.cpp cli/motif1k_pipeline_test.cpp cli/faults_test.cpp cli/hostile_inputs_test.cpp cli/crash_consistency_test.cpp
       cli/serve_cli_test.cpp
  DEPS motif_serve motif_eval motif_train motif_data motif_lora nlohmann_json::nlohmann_json)

# tests/fuzz: the fuzz targets over their seed and regression corpora (scripts/fuzz.sh fuzzes them).
set(MOTIF_FUZZ_SEED_SRCS fuzz/seed_corpus_test.cpp fuzz/fuzz_support.cpp fuzz/targets/safetensors_header.cpp
    fuzz/targets/yaml_reader.cpp fuzz/targets/manifest.cpp fuzz/targets/llava_files.cpp
    fuzz/targets/adapter_config.cpp fuzz/targets/shard_metadata.cpp fuzz/targets/shard_index.cpp
    fuzz/targets/serve_request.cpp)
motif_torch_free(${MOTIF_FUZZ_SEED_SRCS})
motif_test(fuzz_seed_tests SRCS ${MOTIF_FUZZ_SEED_SRCS} DEPS motif_serve motif_data motif_lora motif_weights)
target_compile_definitions(fuzz_seed_tests PRIVATE MOTIF_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
