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
option(MOTIF_TEST_O0 "Compile the tests' own code at -O0 (the libraries they test keep -O2)" ON)
option(MOTIF_WERROR "Treat warnings in our code as errors" OFF)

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

add_subdirectory(common)
add_subdirectory(model)
add_subdirectory(lora)
add_subdirectory(data)
add_subdirectory(train)
add_subdirectory(cli)

enable_testing()
add_subdirectory(tests)
