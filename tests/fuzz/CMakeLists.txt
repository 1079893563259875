# libFuzzer targets for the parsers of untrusted files, built by scripts/fuzz.sh with clang and
# ASan + UBSan, apart from the main build: each target compiles only its parser's sources, so no
# LibTorch is involved. The same targets run over tests/fuzz/corpus/ in the test suite (FuzzSeeds).
cmake_minimum_required(VERSION 3.18)
project(motif_fuzz C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(OpenCV REQUIRED COMPONENTS core)

get_filename_component(MOTIF_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(PROJECT_SOURCE_DIR ${MOTIF_ROOT})
configure_file(${MOTIF_ROOT}/cmake/build_paths.h.in ${CMAKE_BINARY_DIR}/generated/motif/build_paths.h @ONLY)
# The tokenizer is linked for the prompt parser only; no shim is loaded here.
file(WRITE ${CMAKE_BINARY_DIR}/generated/processor/spm_shim_path.h
  "#pragma once\n#define MOTIF_SPM_SHIM_BUILD_PATH \"\"\n")

set(MOTIF_SANITIZERS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)

# The parsers' sources (torch-free) as one library, instrumented for coverage (fuzzer-no-link).
add_library(motif_fuzz_parsers STATIC
  ${MOTIF_ROOT}/common/error.cpp ${MOTIF_ROOT}/common/log.cpp ${MOTIF_ROOT}/common/atomic_file.cpp
  ${MOTIF_ROOT}/common/yaml_reader.cpp ${MOTIF_ROOT}/common/install_paths.cpp ${MOTIF_ROOT}/common/fault_points.cpp ${MOTIF_ROOT}/common/output_policy.cpp
  ${MOTIF_ROOT}/weights/safetensors_header.cpp ${MOTIF_ROOT}/weights/shard_index.cpp
  ${MOTIF_ROOT}/data/manifest.cpp ${MOTIF_ROOT}/data/motif1k_manifest.cpp ${MOTIF_ROOT}/data/llava_files.cpp
  ${MOTIF_ROOT}/data/shard_reader.cpp ${MOTIF_ROOT}/data/shard_format.cpp ${MOTIF_ROOT}/common/exit_guard.cpp
  ${MOTIF_ROOT}/processor/prompt.cpp ${MOTIF_ROOT}/processor/tokenizer.cpp
  ${MOTIF_ROOT}/lora/lora_config.cpp
  ${MOTIF_ROOT}/serve/requests.cpp ${MOTIF_ROOT}/serve/base64.cpp ${MOTIF_ROOT}/serve/image_header.cpp
  ${MOTIF_ROOT}/tests/fuzz/fuzz_support.cpp)
target_include_directories(motif_fuzz_parsers PUBLIC ${MOTIF_ROOT} ${CMAKE_BINARY_DIR}/generated ${HDF5_INCLUDE_DIRS})
target_compile_options(motif_fuzz_parsers PUBLIC -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer -g -O1)
target_link_libraries(motif_fuzz_parsers PUBLIC fmt::fmt yaml-cpp nlohmann_json::nlohmann_json ${HDF5_LIBRARIES}
                      ${HDF5_CXX_LIBRARIES} opencv_core ${CMAKE_DL_LIBS})

foreach(target safetensors_header shard_index yaml_reader manifest llava_files adapter_config shard_metadata serve_request)
  add_executable(fuzz_${target} ${MOTIF_ROOT}/tests/fuzz/targets/${target}.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE MOTIF_LIBFUZZER)
  target_compile_options(fuzz_${target} PRIVATE ${MOTIF_SANITIZERS})
  target_link_options(fuzz_${target} PRIVATE ${MOTIF_SANITIZERS})
  target_link_libraries(fuzz_${target} PRIVATE motif_fuzz_parsers)
endforeach()
