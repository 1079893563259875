#include "serve/detector_service.h"

#include <fmt/format.h>

#include <ATen/Parallel.h>

#include "common/error.h"
#include "common/log.h"
#include "data/video_frames.h"
#include "eval/detector.h"
#include "eval/ranking.h"
#include "kernels/batch_invariant.h"
#include "kernels/threads.h"
#include "processor/prompt.h"
#include "serve/api_error.h"
#include "serve/base64.h"
#include "train/group_batch.h"

namespace motif::serve {
namespace {
using nlohmann::json;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

json batch_json(const JobResult& r) {
  return {{"jobs", r.batch.jobs}, {"rows", r.batch.rows}, {"model_seconds", r.batch.seconds},
          {"queued_seconds", r.queued_seconds}};
}

}  // namespace

DetectorService::DetectorService(train::Session session, eval::ScoringInputs inputs, ServiceOptions options)
    : session_(std::move(session)),
      renderer_(std::move(inputs)),
      options_(std::move(options)),
      started_(std::chrono::steady_clock::now()) {
  MOTIF_CHECK(options_.group_rows > 0 && options_.pair_batch > 0, "serve: batch sizes must be positive");
  queue_ = std::make_unique<ScoringQueue>(
      [this](const std::vector<const Job*>& jobs) {
        // The model thread computes with the process's thread policy, as the commands do.
        static thread_local const bool threads_applied = (reapply_thread_policy(), true);
        (void)threads_applied;
        return score_jobs(jobs);
      },
      options_.queue);
}

DetectorService::~DetectorService() { drain(); }

void DetectorService::drain() { queue_->drain(); }

cv::Mat DetectorService::render(const MotionInput& in) const {
  try {
    return in.is_trajectory ? renderer_.last_frame_bytes(in.image, in.trajectory, fmt::format("'{}'", in.field))
                            : renderer_.image_bytes(in.image, fmt::format("'{}'", in.field));
  } catch (const DataError& e) {
    bad_request(e.what());
  }
}

// On the model thread. Group jobs: each job's descriptions in pieces of group_rows (one
// shared-prefix group each, as score_examples cuts them), the pieces of all jobs packed in order
// into forward passes of at most max_rows rows. With batch-invariant products a pass takes only
// pieces of the first one's shape (each piece then computes exactly as it would alone; the others
// follow in passes of their own). A pairs job: score_examples as motif rank runs it.
std::vector<std::vector<eval::Scored>> DetectorService::score_jobs(const std::vector<const Job*>& jobs) {
  auto& model = session_.model;
  const auto& builder = *session_.builder;
  std::vector<std::vector<eval::Scored>> out(jobs.size());
  if (jobs.size() == 1 && jobs[0]->kind == JobKind::kPairs) {
    out[0] = eval::score_examples(model, builder, jobs[0]->examples, options_.pair_batch);
    const auto n = static_cast<int64_t>(jobs[0]->examples.size());
    forward_passes_ += (n + options_.pair_batch - 1) / options_.pair_batch;
    return out;
  }
  struct Piece {
    size_t job, first, count;
    std::vector<train::Example> group;
    std::vector<eval::Scored> scored;
  };
  std::vector<Piece> pieces;
  for (size_t j = 0; j < jobs.size(); ++j) {
    MOTIF_CHECK(jobs[j]->kind == JobKind::kGroup, "a pairs job batched with others");
    const auto& ex = jobs[j]->examples;
    for (size_t first = 0; first < ex.size(); first += static_cast<size_t>(options_.group_rows)) {
      const size_t count = std::min(ex.size() - first, static_cast<size_t>(options_.group_rows));
      pieces.push_back({j, first, count,
                        {ex.begin() + static_cast<std::ptrdiff_t>(first), ex.begin() + static_cast<std::ptrdiff_t>(first + count)},
                        {}});
    }
  }
  const bool exact = options_.queue.max_rows > 1 && batch_invariant_products();
  std::vector<train::GroupShape> shapes;
  if (exact) {
    for (const auto& piece : pieces) shapes.push_back(train::group_shape(builder, piece.group));
  }
  std::vector<bool> done(pieces.size(), false);
  for (size_t head = 0; head < pieces.size(); ++head) {
    if (done[head]) continue;
    std::vector<size_t> in_pass;
    int64_t rows = 0;
    for (size_t p = head; p < pieces.size(); ++p) {
      if (done[p] || (exact && !(shapes[p] == shapes[head]))) continue;
      if (!in_pass.empty() && rows + static_cast<int64_t>(pieces[p].count) > options_.queue.max_rows) break;
      in_pass.push_back(p);
      done[p] = true;
      rows += static_cast<int64_t>(pieces[p].count);
    }
    std::vector<std::vector<train::Example>> groups;
    for (const size_t p : in_pass) groups.push_back(std::move(pieces[p].group));
    const auto scored = eval::score_group_batch(model, builder, train::build_group_batch(builder, groups));
    ++forward_passes_;
    size_t at = 0;
    for (const size_t p : in_pass) {
      pieces[p].scored.assign(scored.begin() + static_cast<std::ptrdiff_t>(at),
                              scored.begin() + static_cast<std::ptrdiff_t>(at + pieces[p].count));
      at += pieces[p].count;
    }
  }
  for (auto& piece : pieces) out[piece.job].insert(out[piece.job].end(), piece.scored.begin(), piece.scored.end());
  return out;
}

json DetectorService::score(const ScoreRequest& r) {
  const auto t0 = std::chrono::steady_clock::now();
  const cv::Mat image = render(r.input);
  Job job;
  job.kind = JobKind::kGroup;
  for (const auto& m : r.motions) {
    train::Example ex;
    ex.image = image;
    ex.task = r.task;
    ex.motion = m;
    ex.demo_id = "request";
    job.examples.push_back(std::move(ex));
  }
  const JobResult result = queue_->submit(std::move(job)).get();
  const auto rule = r.threshold ? eval::DecisionRule::threshold(*r.threshold) : options_.decision;
  json results = json::array();
  for (size_t i = 0; i < result.scores.size(); ++i) {
    results.push_back({{"motion", r.motions[i]},
                       {"p1", result.scores[i].p1},
                       {"logit_diff", result.scores[i].logit_diff},
                       {"decision", rule.decide(result.scores[i].p1)}});
  }
  json j = {{"input_kind", r.input.is_trajectory ? "trajectory" : "image"},
            {"representation", r.input.is_trajectory ? json(renderer_.inputs().representation.name()) : json(nullptr)},
            {"image_size", renderer_.inputs().image_size},
            {"task", r.task},
            {"decision_rule", rule.describe()},
            {"threshold", rule.is_argmax() ? json(nullptr) : json(rule.value())},
            {"results", results},
            {"batch", batch_json(result)},
            {"seconds", seconds_since(t0)}};
  if (r.return_image) j["image_png"] = base64_encode(data::encode_rgb_image(image, ".png", "the rendered image"));
  return j;
}

json DetectorService::rank(const RankRequest& r) {
  const auto t0 = std::chrono::steady_clock::now();
  Job job;
  job.kind = JobKind::kPairs;
  for (const auto& c : r.candidates) {
    train::Example ex;
    ex.image = render(c);
    ex.task = r.task;
    ex.motion = r.motion;
    ex.demo_id = c.name;
    job.examples.push_back(std::move(ex));
  }
  const JobResult result = queue_->submit(std::move(job)).get();
  std::vector<eval::RankedCandidate> rows;
  for (size_t i = 0; i < result.scores.size(); ++i) {
    rows.push_back({r.candidates[i].name, "", r.candidates[i].is_trajectory, result.scores[i].p1,
                    result.scores[i].logit_diff});
  }
  json ranking = json::array();
  for (const auto& c : eval::rank_candidates(rows, r.top)) {
    ranking.push_back({{"rank", c.rank_p1},
                       {"name", c.name},
                       {"p1", c.p1},
                       {"logit_diff", c.logit_diff},
                       {"rank_logit_diff", c.rank_logit}});
  }
  return {{"task", r.task},
          {"motion", r.motion},
          {"scored", rows.size()},
          {"ranking", ranking},
          {"batch", batch_json(result)},
          {"seconds", seconds_since(t0)}};
}

json DetectorService::info() const {
  const auto& c = session_.config;
  json j = options_.description;
  j["representation"] = renderer_.inputs().representation.name();
  j["image_size"] = renderer_.inputs().image_size;
  j["inputs_from"] = renderer_.inputs().origin;
  j["question_template"] = processor::question_text(c.data.question, "<TASK>", "<MOTION>");
  j["system_prompt"] = session_.builder->settings().system;
  j["model_image_size"] = session_.model_config.vision.image_size;
  j["threads"] = at::get_num_threads();
  j["decision_rule"] = options_.decision.describe();
  j["batching"] = {{"group_rows", options_.group_rows},
                   {"pair_batch", options_.pair_batch},
                   {"batch_rows", options_.queue.max_rows},
                   {"batch_invariant_products", batch_invariant_products()},
                   {"exact", options_.queue.max_rows == 1 || batch_invariant_products()},
                   {"max_wait_ms", static_cast<double>(options_.queue.max_wait.count()) / 1000.0},
                   {"queue_capacity", options_.queue.capacity}};
  j["limits"] = {{"max_descriptions", options_.limits.max_descriptions},
                 {"max_candidates", options_.limits.max_candidates},
                 {"max_pixels", options_.limits.max_pixels},
                 {"max_text_bytes", options_.limits.max_text_bytes},
                 {"max_trajectory_points", options_.limits.max_trajectory_points}};
  return j;
}

json DetectorService::health() const {
  return {{"status", "ok"},
          {"uptime_seconds", seconds_since(started_)},
          {"waiting", queue_->waiting()},
          {"served", queue_->served()},
          {"batches", queue_->batches()},
          {"forward_passes", forward_passes_.load()}};
}

}  // namespace motif::serve
