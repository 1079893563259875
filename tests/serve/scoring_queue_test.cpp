// The model thread's queue with a stand-in scorer (no model): what arrives together is batched up
// to max_rows, a pairs job runs alone, a full queue refuses with 503, drain() finishes the queue,
// and a scorer's error reaches every request of its batch.
#include <gmock/gmock.h>

#include <atomic>

#include "serve/api_error.h"
#include "serve/scoring_queue.h"

namespace motif::serve {
namespace {
using namespace std::chrono_literals;

Job job_of(int rows, JobKind kind = JobKind::kGroup) {
  Job j;
  j.kind = kind;
  j.examples.resize(static_cast<size_t>(rows));
  for (int i = 0; i < rows; ++i) j.examples[static_cast<size_t>(i)].motion = std::to_string(rows * 100 + i);
  return j;
}

// Scores each example as its motion's number; records the batches' job counts.
struct FakeScorer {
  std::vector<int64_t>* batch_jobs;
  std::chrono::milliseconds delay{0};
  std::vector<std::vector<eval::Scored>> operator()(const std::vector<const Job*>& jobs) const {
    std::this_thread::sleep_for(delay);
    batch_jobs->push_back(static_cast<int64_t>(jobs.size()));
    std::vector<std::vector<eval::Scored>> out;
    for (const Job* j : jobs) {
      auto& scores = out.emplace_back();
      for (const auto& ex : j->examples) scores.push_back({std::stod(ex.motion), 0.0});
    }
    return out;
  }
};

TEST(ScoringQueue, BatchesWhatArrivesTogetherUpToMaxRows) {
  std::vector<int64_t> batches;
  // The first batch holds the model thread 100 ms, so the next five jobs queue up meanwhile.
  std::atomic<bool> first{true};
  ScoringQueue q(
      [&](const std::vector<const Job*>& jobs) {
        if (first.exchange(false)) std::this_thread::sleep_for(100ms);
        return FakeScorer{&batches}(jobs);
      },
      {64, /*max_rows=*/10, 1ms});
  auto f0 = q.submit(job_of(1));
  std::this_thread::sleep_for(20ms);
  std::vector<std::future<JobResult>> rest;
  for (int i = 0; i < 5; ++i) rest.push_back(q.submit(job_of(4)));  // 4 + 4 fit in 10, the third does not
  EXPECT_EQ(f0.get().scores.at(0).p1, 100.0);
  for (auto& f : rest) {
    const auto r = f.get();
    ASSERT_EQ(r.scores.size(), 4u);
    EXPECT_EQ(r.scores[3].p1, 403.0);
    EXPECT_LE(r.batch.rows, 10);
  }
  q.drain();
  EXPECT_THAT(batches, ::testing::ElementsAre(1, 2, 2, 1));
  EXPECT_EQ(q.served(), 6);
  EXPECT_EQ(q.batches(), 4);
}

TEST(ScoringQueue, APairsJobRunsAlone) {
  std::vector<int64_t> batches;
  ScoringQueue q(FakeScorer{&batches, 50ms}, {64, 100, 1ms});
  auto a = q.submit(job_of(2));
  std::this_thread::sleep_for(10ms);
  auto b = q.submit(job_of(3, JobKind::kPairs));
  auto c = q.submit(job_of(2));
  auto d = q.submit(job_of(2));
  a.get(), b.get(), c.get(), d.get();
  q.drain();
  EXPECT_THAT(batches, ::testing::ElementsAre(1, 1, 2));
}

TEST(ScoringQueue, AFullQueueRefusesWith503) {
  std::vector<int64_t> batches;
  ScoringQueue q(FakeScorer{&batches, 100ms}, {/*capacity=*/2, 1, 0ms});
  auto running = q.submit(job_of(1));
  std::this_thread::sleep_for(20ms);  // the first is on the model thread now
  auto w1 = q.submit(job_of(1));
  auto w2 = q.submit(job_of(1));
  try {
    q.submit(job_of(1));
    FAIL() << "a third waiting job was accepted";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 503);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("queue is full"));
  }
  running.get(), w1.get(), w2.get();
}

TEST(ScoringQueue, DrainFinishesEveryQueuedJobThenRefuses) {
  std::vector<int64_t> batches;
  ScoringQueue q(FakeScorer{&batches, 30ms}, {64, 1, 0ms});
  std::vector<std::future<JobResult>> futures;
  for (int i = 0; i < 4; ++i) futures.push_back(q.submit(job_of(1)));
  q.drain();
  for (auto& f : futures) EXPECT_EQ(f.wait_for(0s), std::future_status::ready);
  EXPECT_EQ(q.served(), 4);
  EXPECT_THROW(q.submit(job_of(1)), ApiError);
}

TEST(ScoringQueue, AScorerErrorReachesEveryRequestOfItsBatch) {
  ScoringQueue q([](const std::vector<const Job*>&) -> std::vector<std::vector<eval::Scored>> {
    throw std::runtime_error("model failed");
  },
                 {64, 10, 0ms});
  auto f = q.submit(job_of(2));
  EXPECT_THROW(f.get(), std::runtime_error);
  auto g = q.submit(job_of(1));  // the thread keeps serving
  EXPECT_THROW(g.get(), std::runtime_error);
}

}  // namespace
}  // namespace motif::serve
