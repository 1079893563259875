include(GoogleTest)
add_library(motif_test_support STATIC support/test_support.cpp)
target_include_directories(motif_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motif_test_support PUBLIC motif_common GTest::gtest GTest::gmock ${TORCH_LIBRARIES})
target_compile_definitions(motif_test_support PRIVATE
  MOTIF_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  MOTIF_BINARY_PATH="$<TARGET_FILE:motif>")
add_dependencies(motif_test_support motif)

motif_test(model_tests
  SRCS model/safetensors_test.cpp
  DEPS motif_model)

set(MOTIF_METRICS_TEST_SRCS
  train/metrics_test.cpp
  train/report_test.cpp
  train/plot_test.cpp)
set_source_files_properties(${MOTIF_METRICS_TEST_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
motif_test(metrics_tests
  SRCS ${MOTIF_METRICS_TEST_SRCS}
  DEPS motif_train_metrics)
