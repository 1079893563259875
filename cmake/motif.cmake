# Shared build helpers: warnings, the one torch PCH, library and test definitions.

add_library(motif_warnings INTERFACE)
target_compile_options(motif_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wno-unused-parameter
  # Aggregates with default member initializers are brace-initialized in part on purpose.
  -Wno-missing-field-initializers)
if(MOTIF_WERROR)
  target_compile_options(motif_warnings INTERFACE -Werror)
endif()

# motif_library(NAME SRCS ... DEPS ... [NO_PCH])
# One static library per folder. The first library created with PCH owns <torch/torch.h>'s
# precompiled header; every later one reuses it (same flags, so one ~560 MB .gch for the build).
set(MOTIF_PCH_OWNER "" CACHE INTERNAL "")
# motif_share_pch(TARGET OWNER_VAR): the first target recorded in OWNER_VAR precompiles
# <torch/torch.h>; every later one reuses that PCH (which needs the same compile flags).
function(motif_share_pch target owner_var)
  if(NOT MOTIF_PCH)
    return()
  endif()
  if("${${owner_var}}" STREQUAL "")
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
    set(${owner_var} ${target} CACHE INTERNAL "")
  else()
    target_precompile_headers(${target} REUSE_FROM ${${owner_var}})
  endif()
endfunction()

function(motif_use_pch target)
  motif_share_pch(${target} MOTIF_PCH_OWNER)
endfunction()

# motif_unity(TARGET): with MOTIF_UNITY_BUILD, the target's torch-including sources compile as
# unity batches of MOTIF_UNITY_BATCH_SIZE files: each batch loads the ~560 MB precompiled header
# and instantiates torch's templates once instead of once per file.
function(motif_unity target)
  if(MOTIF_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${MOTIF_UNITY_BATCH_SIZE})
  endif()
endfunction()

# motif_torch_free(SRCS ...): sources that include no torch header compile on their own, without
# the torch precompiled header (a few seconds each instead of ~10 s for loading it).
function(motif_torch_free)
  set_source_files_properties(${ARGN} PROPERTIES SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endfunction()

function(motif_library name)
  cmake_parse_arguments(ARG "NO_PCH" "" "SRCS;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  motif_unity(${name})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  # OpenMP (PUBLIC: every user compiles with it too): at::parallel_for in our code then splits
  # over ATen's threads (libtorch's libgomp), and the PCH's flags match every target reusing it.
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} OpenMP::OpenMP_CXX PRIVATE motif_warnings)
  if(NOT ARG_NO_PCH)
    motif_use_pch(${name})
  endif()
endfunction()

# Test code — not the code it tests — compiles at -O0 with MOTIF_TEST_O0: it only drives the
# libraries, which keep -O2, and -O0 halves its compile time (every CI run builds all of it from
# scratch). GCC refuses a PCH built at another optimisation level, so test code shares a second,
# -O0 <torch/torch.h> PCH owned by the first test target.
set(MOTIF_TEST_PCH_OWNER "" CACHE INTERNAL "")
function(motif_test_code target)
  if(NOT MOTIF_TEST_O0)
    motif_use_pch(${target})
    return()
  endif()
  target_compile_options(${target} PRIVATE -O0)
  motif_share_pch(${target} MOTIF_TEST_PCH_OWNER)
endfunction()

# motif_test(NAME SRCS ... DEPS ...): one gtest binary per library, discovered into ctest.
function(motif_test name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} motif_test_support GTest::gmock GTest::gtest_main motif_warnings
                                        OpenMP::OpenMP_CXX)
  motif_test_code(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)
endfunction()
