// The detector behind `motif serve`: one loaded model, the inputs renderer, the scoring queue and
// the API's JSON answers. Handler threads call score()/rank() concurrently; each renders its
// images on its own thread, submits one job and waits; the model thread batches jobs.
//
// A /v1/score request is scored as `motif score` scores it: its descriptions as shared-prefix
// groups of at most `group_rows` (score's --batch-size), one forward pass each — the same bits.
// With QueueOptions::max_rows > 1 the groups of requests that arrive together run as one forward
// pass of at most max_rows rows: faster on small models, and P(1) within 1e-5 of motif score's
// (the GEMMs block by row count; tests/serve/batching_test.cpp). With batch-invariant products
// (kernels/batch_invariant.h) a pass takes only groups of one shape, and the answers are
// `motif score --batch-invariant`'s bit for bit. A /v1/rank request is scored as
// `motif rank` scores a folder: pairs in batches of `pair_batch` (rank's --batch-size), as one job.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "eval/metrics.h"
#include "eval/scoring_inputs.h"
#include "serve/requests.h"
#include "serve/scoring_queue.h"
#include "train/session.h"

namespace motif::serve {

struct ServiceOptions {
  int64_t group_rows = 16;  // descriptions per shared-prefix group (motif score --batch-size)
  int64_t pair_batch = 16;  // rank candidates per forward pass (motif rank --batch-size)
  RequestLimits limits;
  QueueOptions queue;
  eval::DecisionRule decision = eval::DecisionRule::argmax();  // when a request gives no threshold
  nlohmann::json description;  // what /v1/info says about the model (name, paths, dtype, threads)
};

class DetectorService {
 public:
  DetectorService(train::Session session, eval::ScoringInputs inputs, ServiceOptions options);
  ~DetectorService();

  nlohmann::json score(const ScoreRequest& request);
  nlohmann::json rank(const RankRequest& request);
  nlohmann::json info() const;
  nlohmann::json health() const;

  // Finishes every queued job; later requests get 503.
  void drain();

  const ServiceOptions& options() const { return options_; }

 private:
  cv::Mat render(const MotionInput& input) const;
  std::vector<std::vector<eval::Scored>> score_jobs(const std::vector<const Job*>& jobs);

  train::Session session_;
  eval::InputRenderer renderer_;
  ServiceOptions options_;
  std::chrono::steady_clock::time_point started_;
  std::atomic<int64_t> forward_passes_{0};
  std::unique_ptr<ScoringQueue> queue_;  // last: its model thread uses the members above
};

}  // namespace motif::serve
