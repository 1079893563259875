include(GoogleTest)
add_library(motif_test_support STATIC support/test_support.cpp)
target_include_directories(motif_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motif_test_support PUBLIC motif_common GTest::gtest GTest::gmock ${TORCH_LIBRARIES})
target_compile_definitions(motif_test_support PRIVATE
  MOTIF_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  MOTIF_BINARY_PATH="$<TARGET_FILE:motif>")
add_dependencies(motif_test_support motif)

motif_test(model_tests
  SRCS model/safetensors_test.cpp model/llava_parity_test.cpp model/weight_loader_test.cpp
       model/cli_test.cpp
  DEPS motif_model)

motif_test(data_tests
  SRCS data/tokenizer_test.cpp data/prompt_test.cpp data/image_preprocess_test.cpp data/cli_data_test.cpp
  DEPS motif_data motif_model nlohmann_json::nlohmann_json)

motif_test(lora_tests
  SRCS lora/lora_config_test.cpp lora/lora_golden_test.cpp lora/adapter_io_test.cpp
       lora/cli_lora_test.cpp
  DEPS motif_lora motif_model)
