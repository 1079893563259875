# Torch-free infrastructure: errors, logging, atomic files, the strict YAML reader, hashing, the
# program's own file locations.
motif_library(motif_common NO_PCH
  SRCS error.cpp log.cpp atomic_file.cpp yaml_reader.cpp install_paths.cpp output_policy.cpp staged_files.cpp byte_size.cpp folder_lock.cpp exit_guard.cpp fault_points.cpp image_limits.cpp memory_usage.cpp allocator.cpp mapped_pages.cpp
  DEPS fmt::fmt yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(motif_common PUBLIC ${CMAKE_BINARY_DIR}/generated)
