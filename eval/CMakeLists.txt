# Evaluation: confusion metrics, reports (Markdown/CSV/JSON), OpenCV plots, rankings (torch-free),
# the detector read-out and evaluation over shards.
set(MOTIF_EVAL_TORCH_FREE_SRCS metrics.cpp report.cpp plot.cpp ranking.cpp vqa_answers.cpp run_shards_check.cpp)
motif_library(motif_eval
  SRCS ${MOTIF_EVAL_TORCH_FREE_SRCS} detector.cpp scoring_inputs.cpp evaluation.cpp vqa_evaluation.cpp in_run_evaluator.cpp
  DEPS motif_train motif_common fmt::fmt nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
motif_torch_free(${MOTIF_EVAL_TORCH_FREE_SRCS})
