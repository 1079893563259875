cmake_minimum_required(VERSION 3.18)
# C is needed: FindHDF5 fails to configure with CXX alone.
project(motif LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(MOTIF_PCH "Precompile <torch/torch.h> once and share it" ON)
option(MOTIF_UNITY_BUILD "Compile each library's torch-including sources as unity batches" ON)
set(MOTIF_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per unity batch (MOTIF_UNITY_BUILD)")
option(MOTIF_TEST_O0 "Compile the tests' own code at -O0 (the libraries they test keep -O2)" ON)
option(MOTIF_WERROR "Treat warnings in our code as errors" OFF)
# MOTIF_SANITIZE=address,undefined (scripts/sanitize.sh): every target of ours is built with those
# sanitizers, the binary without tcmalloc (ASan brings its own allocator); the SentencePiece shim
# stays uninstrumented (processor/CMakeLists.txt).
set(MOTIF_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for our code (empty: none)")
if(MOTIF_SANITIZE)
  add_compile_options(-fsanitize=${MOTIF_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MOTIF_SANITIZE})
endif()

find_program(CCACHE ccache)
if(CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE})
endif()

find_package(Torch REQUIRED)
# at::parallel_for is a header template over `#pragma omp parallel`: without -fopenmp our own
# kernels' parallel_for loops would run on the calling thread only.
find_package(OpenMP REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs video videoio)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SPM REQUIRED IMPORTED_TARGET sentencepiece)

include(cmake/motif.cmake)
configure_file(cmake/build_paths.h.in ${CMAKE_BINARY_DIR}/generated/motif/build_paths.h @ONLY)

# Installed layout (cmake --install build --prefix P): P/bin/motif, the SentencePiece shim in
# P/lib/motif, the shipped configs (presets, recipes, the demo tokenizer) in P/share/motif/configs.
set(MOTIF_INSTALL_LIBDIR lib/motif)
set(MOTIF_INSTALL_DATADIR share/motif)

# The rooms, lowest first: each uses only the ones above it in this list.
add_subdirectory(common)     # torch-free infrastructure
add_subdirectory(kernels)    # GEMM engines, threads, vector math, fused autograd Functions
add_subdirectory(model)      # the architecture
add_subdirectory(weights)    # weight I/O and checkpoints
add_subdirectory(lora)       # PEFT-exact LoRA
add_subdirectory(processor)  # tokenizer, prompt, image preprocessing
add_subdirectory(data)       # dataset pipeline: manifests, representations, shards, streams
add_subdirectory(distributed)  # process groups (c10d Gloo), the torchrun-style launcher
add_subdirectory(train)      # the training loop
add_subdirectory(eval)       # metrics, reports, plots, the detector read-out, evaluation
add_subdirectory(sweep)      # ablation sweeps
add_subdirectory(bench)      # motif bench
add_subdirectory(serve)      # motif serve: the detector over HTTP, the page
add_subdirectory(cli)        # the motif binary

install(DIRECTORY configs/ DESTINATION ${MOTIF_INSTALL_DATADIR}/configs)

# tests/ mirrors the rooms, one gtest binary each. scripts/demo.sh builds only the `motif` target.
enable_testing()
add_subdirectory(tests)
