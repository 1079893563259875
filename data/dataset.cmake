# motif_dataset: raw demonstrations -> motion representations -> pairs -> HDF5 shards -> stream.
find_package(Threads REQUIRED)
# Included from data/CMakeLists.txt. No torch in these translation units (they compile in seconds).
set(MOTIF_DATASET_SRCS
  manifest.cpp
  motif1k_manifest.cpp
  video_frames.cpp
  square_image.cpp
  traj_overlay.cpp
  frame_embedding.cpp
  storyboard.cpp
  flow_tracks.cpp
  representation.cpp
  text_similarity.cpp
  negatives.cpp
  shard_format.cpp
  shard_writer.cpp
  shard_reader.cpp
  shard_features.cpp
  pair_stream.cpp
  build_shards.cpp
  shard_inspect.cpp
  synth_motions.cpp
  synth_render.cpp
  synth.cpp
  demo_folder.cpp)
list(TRANSFORM MOTIF_DATASET_SRCS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
motif_library(motif_dataset
  SRCS ${MOTIF_DATASET_SRCS}
  DEPS motif_common motif_data fmt::fmt nlohmann_json::nlohmann_json hdf5::hdf5_cpp hdf5::hdf5
       opencv_core opencv_imgproc opencv_imgcodecs opencv_video opencv_videoio Threads::Threads
  NO_PCH)
set_source_files_properties(${MOTIF_DATASET_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
