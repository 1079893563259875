#include "serve/scoring_queue.h"

#include <fmt/format.h>

#include "common/error.h"
#include "serve/api_error.h"

namespace motif::serve {
namespace {
int64_t rows_of(const Job& job) { return static_cast<int64_t>(job.examples.size()); }
}  // namespace

ScoringQueue::ScoringQueue(BatchScorer scorer, QueueOptions options)
    : scorer_(std::move(scorer)), options_(options) {
  MOTIF_CHECK(options_.capacity > 0 && options_.max_rows > 0, "scoring queue: capacity {} and max rows {} must be positive",
              options_.capacity, options_.max_rows);
  thread_ = std::thread([this] { run(); });
}

ScoringQueue::~ScoringQueue() { drain(); }

std::future<JobResult> ScoringQueue::submit(Job job) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (draining_) throw ApiError(503, "the server is shutting down");
  if (static_cast<int64_t>(queue_.size()) >= options_.capacity) {
    throw ApiError(503, fmt::format("the scoring queue is full ({} requests waiting); retry later", queue_.size()));
  }
  Pending p{std::move(job), {}, std::chrono::steady_clock::now()};
  auto future = p.promise.get_future();
  queue_.push_back(std::move(p));
  lock.unlock();
  arrived_.notify_one();
  return future;
}

void ScoringQueue::drain() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    draining_ = true;
  }
  arrived_.notify_all();
  if (thread_.joinable()) thread_.join();
}

int64_t ScoringQueue::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int64_t>(queue_.size());
}

int64_t ScoringQueue::served() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return served_;
}

int64_t ScoringQueue::batches() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return batches_;
}

// The oldest job; if it is a group, then every further group (in arrival order) that fits in
// max_rows, waiting up to max_wait after the first for late arrivals. Empty when drained.
std::vector<ScoringQueue::Pending> ScoringQueue::next_batch(std::unique_lock<std::mutex>& lock) {
  arrived_.wait(lock, [&] { return !queue_.empty() || draining_; });
  std::vector<Pending> batch;
  if (queue_.empty()) return batch;
  batch.push_back(std::move(queue_.front()));
  queue_.pop_front();
  if (batch.front().job.kind != JobKind::kGroup) return batch;
  int64_t rows = rows_of(batch.front().job);
  const auto deadline = std::chrono::steady_clock::now() + options_.max_wait;
  while (rows < options_.max_rows) {
    if (queue_.empty()) {
      if (draining_ || !arrived_.wait_until(lock, deadline, [&] { return !queue_.empty() || draining_; })) break;
      if (queue_.empty()) break;
    }
    const Job& next = queue_.front().job;
    if (next.kind != JobKind::kGroup || rows + rows_of(next) > options_.max_rows) break;
    rows += rows_of(next);
    batch.push_back(std::move(queue_.front()));
    queue_.pop_front();
  }
  return batch;
}

void ScoringQueue::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    auto batch = next_batch(lock);
    if (batch.empty()) return;  // drained
    lock.unlock();
    const auto start = std::chrono::steady_clock::now();
    std::vector<const Job*> jobs;
    BatchStats stats;
    for (const auto& p : batch) {
      jobs.push_back(&p.job);
      stats.rows += rows_of(p.job);
    }
    stats.jobs = static_cast<int64_t>(jobs.size());
    try {
      auto scores = scorer_(jobs);
      MOTIF_CHECK(scores.size() == batch.size(), "scorer returned {} results for {} jobs", scores.size(), batch.size());
      stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      for (size_t i = 0; i < batch.size(); ++i) {
        JobResult r{std::move(scores[i]), stats,
                    std::chrono::duration<double>(start - batch[i].submitted).count()};
        batch[i].promise.set_value(std::move(r));
      }
    } catch (...) {
      for (auto& p : batch) p.promise.set_exception(std::current_exception());
    }
    lock.lock();
    served_ += static_cast<int64_t>(batch.size());
    ++batches_;
  }
}

}  // namespace motif::serve
