// motif rank --run RUN | --model M --adapter A  --task T --motion M --demos DIR
//            [--representation R] [--top K] [--out FILE.csv|FILE.md] [--strict]
// Scores every demo of DIR (each sub-folder that is a demo folder, each image file) against one
// motion description and ranks them by P(1) and by logit("1") - logit("0") (eval/ranking.h).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "cli/detector_options.h"
#include "cli/scoring_inputs.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/output_policy.h"
#include "common/log.h"
#include "distributed/process_group.h"
#include "eval/detector.h"
#include "eval/ranking.h"

namespace motif::cli {
namespace {
namespace fs = std::filesystem;

struct RankOptions {
  std::string task, motion, demos, out;
  int64_t top = 0;
  bool strict = false;
};

struct Candidate {
  std::string name, path;
  bool is_demo = false;
};

// Demo folders and image files of `dir`, by name; anything else is reported and left out.
std::vector<Candidate> list_candidates(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DataError(fmt::format("rank: --demos '{}' does not exist or is not a folder", dir));
  std::vector<Candidate> out;
  int64_t ignored = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string path = e.path().string(), name = e.path().filename().string();
    if (e.is_directory() && data::is_demo_folder(path)) {
      out.push_back({name, path, true});
    } else if (e.is_regular_file() && has_image_extension(path)) {
      out.push_back({name, path, false});
    } else {
      ++ignored;
    }
  }
  std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.name < b.name; });
  if (ignored > 0) log_info("rank: {} entries of {} are neither demo folders nor images; ignored", ignored, dir);
  if (out.empty()) {
    throw DataError(fmt::format("rank: no demo folders (frames/, video.mp4, last.png or trajectory.json inside) "
                                "or image files in '{}'",
                                dir));
  }
  return out;
}

}  // namespace

Action register_rank(CLI::App& app) {
  auto* cmd = app.add_subcommand("rank", "rank demos by P(1) (and logit difference) for one motion description");
  auto det = add_detector_options(cmd);
  auto in = add_scoring_input_options(cmd);
  auto o = std::make_shared<RankOptions>();
  cmd->add_option("--task", o->task, "task instruction")->required();
  cmd->add_option("--motion", o->motion, "the motion description to rank against")->required();
  cmd->add_option("--demos", o->demos, "folder of demo folders and/or image files")->required();
  cmd->add_option("--top", o->top, "show (and write) only the K best (default: all)");
  cmd->add_option("--out", o->out, "also write the ranking to FILE.csv or FILE.md (atomically)");
  cmd->add_flag("--strict", o->strict, "a demo that cannot be rendered is an error (default: skipped with a warning)");
  return [det, in, o] {
    const std::string ext = fs::path(o->out).extension().string();
    if (!o->out.empty() && ext != ".csv" && ext != ".md") {
      throw ConfigError(fmt::format("rank: --out '{}': expected a .csv or .md file name", o->out));
    }
    if (o->top < 0) throw ConfigError(fmt::format("rank: --top {} must be positive", o->top));
    if (!o->out.empty()) check_output_file(o->out, {o->demos});
    const auto candidates = list_candidates(o->demos);
    // Under motif launch (WORLD_SIZE > 1) rank r renders and scores batches r, r + w, …; rank 0
    // gathers the rows and writes (the ranking is a total order, so it is the one-process one).
    const auto group = distributed::join_world();
    const int rank = group != nullptr ? group->rank() : 0, world_size = group != nullptr ? group->size() : 1;
    auto session = open_detector(*det);
    InputRenderer renderer(resolve_scoring_inputs(session, *in));
    log_info("rank: {} candidates in {} ({})", candidates.size(), o->demos, renderer.inputs().origin);

    std::vector<eval::RankedCandidate> rows;
    int64_t skipped = 0;
    const auto t0 = std::chrono::steady_clock::now();
    auto last_report = t0;
    const auto total = static_cast<int64_t>(candidates.size());
    for (int64_t from = 0, batch_index = 0; from < total; from += in->batch_size, ++batch_index) {
      if (batch_index % world_size != rank) continue;  // another rank's batch
      std::vector<train::Example> batch;
      std::vector<Candidate> items;
      for (int64_t i = from; i < std::min(total, from + in->batch_size); ++i) {
        const auto& c = candidates[static_cast<size_t>(i)];
        train::Example ex;
        try {
          ex.image = c.is_demo ? renderer.demo_folder(c.path) : renderer.image_file(c.path);
        } catch (const DataError& e) {
          if (o->strict) throw;
          log_warn("rank: skipping {}: {}", c.name, e.what());
          ++skipped;
          continue;
        }
        ex.task = o->task;
        ex.motion = o->motion;
        batch.push_back(std::move(ex));
        items.push_back(c);
      }
      if (!batch.empty()) {
        const auto scored = eval::score_examples(session.model, *session.builder, batch, in->batch_size);
        for (size_t i = 0; i < scored.size(); ++i) {
          rows.push_back({items[i].name, items[i].path, items[i].is_demo, scored[i].p1, scored[i].logit_diff});
        }
      }
      const auto now = std::chrono::steady_clock::now();
      const int64_t done = std::min(total, from + in->batch_size);
      if (std::chrono::duration<double>(now - last_report).count() >= 2.0 || done == total) {
        const double secs = std::chrono::duration<double>(now - t0).count();
        const double rate = static_cast<double>(done) / std::max(secs, 1e-9);
        log_info("rank: {}/{} demos scored ({:.1f}/s, ETA {:.0f}s)", done, total, rate,
                 static_cast<double>(total - done) / std::max(rate, 1e-9));
        last_report = now;
      }
    }
    if (group != nullptr) {
      std::vector<eval::RankedCandidate> all;
      for (const auto& part : group->all_gather_bytes("rank/rows", eval::candidates_to_json(rows))) {
        for (auto& c : eval::candidates_from_json(part)) all.push_back(std::move(c));
      }
      int64_t all_skipped = 0;
      for (const auto& part : group->all_gather_bytes("rank/skipped", std::to_string(skipped))) {
        all_skipped += std::stoll(part);
      }
      rows = std::move(all);
      skipped = all_skipped;
      if (rank != 0) return;
    }
    if (rows.empty()) throw DataError(fmt::format("rank: none of the {} candidates in '{}' could be scored", total, o->demos));

    const auto ranked = eval::rank_candidates(rows, o->top);

    const std::string heading =
        fmt::format("task: {}\nmotion: {}\nscored: {} of {} in {}{}\n", o->task, o->motion, rows.size(), total, o->demos,
                    skipped > 0 ? fmt::format(" ({} skipped)", skipped) : "");
    const std::string table = eval::ranking_markdown(ranked);
    std::printf("%s\n%s", heading.c_str(), table.c_str());
    if (!o->out.empty()) {
      write_text_atomically(o->out, ext == ".csv" ? eval::ranking_csv(ranked) : heading + "\n" + table);
      log_info("rank: wrote {}", o->out);
    }
  };
}

}  // namespace motif::cli
