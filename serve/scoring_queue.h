// The server's one model thread and the bounded queue in front of it. HTTP handler threads parse
// and render requests in parallel and submit Jobs; the model thread takes the oldest job, then
// every group job that arrives within `max_wait` (up to `max_rows` rows in all), and hands them to
// the BatchScorer as one batch. A full queue refuses at once (503), never blocks a handler.
//
// Usage:
//   ScoringQueue queue(scorer, {/*capacity=*/64, /*max_rows=*/64, /*max_wait=*/5ms});
//   auto result = queue.submit(std::move(job)).get();   // JobResult: scores + batch stats
//   queue.drain();                                        // SIGTERM: finish what is queued
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "eval/detector.h"
#include "train/batch.h"

namespace motif::serve {

struct QueueOptions {
  int64_t capacity = 64;                    // jobs waiting (not counting the running batch)
  int64_t max_rows = 64;                    // rows (descriptions) per batch of group jobs
  std::chrono::microseconds max_wait{5000}; // how long the first job of a batch waits for others
};

enum class JobKind {
  kGroup,  // /v1/score: one image, one task, its descriptions; batchable with other groups
  kPairs,  // /v1/rank: many images, one description; runs as one job of its own
};

struct Job {
  JobKind kind = JobKind::kGroup;
  std::vector<train::Example> examples;
};

struct BatchStats {
  int64_t jobs = 0, rows = 0;
  double seconds = 0.0;  // the batch's model time
};

struct JobResult {
  std::vector<eval::Scored> scores;  // one per example, in order
  BatchStats batch;
  double queued_seconds = 0.0;  // from submit to the start of its batch
};

class ScoringQueue {
 public:
  // Scores one batch: the jobs' examples -> one score vector per job. Called on the model thread.
  using BatchScorer = std::function<std::vector<std::vector<eval::Scored>>(const std::vector<const Job*>&)>;

  ScoringQueue(BatchScorer scorer, QueueOptions options);
  ~ScoringQueue();  // drain()
  ScoringQueue(const ScoringQueue&) = delete;
  ScoringQueue& operator=(const ScoringQueue&) = delete;

  // ApiError 503 when the queue holds `capacity` jobs or is draining. A scorer's exception reaches
  // the future of every job of that batch.
  std::future<JobResult> submit(Job job);

  // Stops taking jobs, finishes every queued one, joins the model thread. Idempotent.
  void drain();

  int64_t waiting() const;   // jobs in the queue
  int64_t served() const;    // jobs finished
  int64_t batches() const;   // batches run
  const QueueOptions& options() const { return options_; }

 private:
  struct Pending {
    Job job;
    std::promise<JobResult> promise;
    std::chrono::steady_clock::time_point submitted;
  };
  void run();
  std::vector<Pending> next_batch(std::unique_lock<std::mutex>& lock);

  BatchScorer scorer_;
  QueueOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable arrived_;
  std::deque<Pending> queue_;
  bool draining_ = false;
  int64_t served_ = 0, batches_ = 0;
  std::thread thread_;
};

}  // namespace motif::serve
