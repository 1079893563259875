# motif_train_metrics: confusion metrics, reports (Markdown/CSV/JSON) and OpenCV plots.
# Kept torch-free and out of the torch PCH so it compiles in seconds; the lead folds it into
# motif_train later.
set(MOTIF_TRAIN_METRICS_SRCS
  ${CMAKE_CURRENT_LIST_DIR}/metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/report.cpp
  ${CMAKE_CURRENT_LIST_DIR}/plot.cpp)
set_source_files_properties(${MOTIF_TRAIN_METRICS_SRCS} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
motif_library(motif_train_metrics NO_PCH
  SRCS ${MOTIF_TRAIN_METRICS_SRCS}
  DEPS motif_common fmt::fmt nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
