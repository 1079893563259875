# Torch-free infrastructure: errors, logging, atomic files, the strict YAML reader, hashing, the
# program's own file locations.
motif_library(motif_common NO_PCH
  SRCS error.cpp log.cpp atomic_file.cpp yaml_reader.cpp install_paths.cpp
  DEPS fmt::fmt yaml-cpp)
target_include_directories(motif_common PUBLIC ${CMAKE_BINARY_DIR}/generated)
