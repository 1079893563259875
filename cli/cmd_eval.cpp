// motif eval --run RUN | --model M --adapter A [--tokenizer T]  --shards DIR --split val|test
//            [--threshold T] [--out DIR] [--feature-cache auto|off|require]
#include <fmt/format.h>

#include <cstdio>

#include "cli/commands.h"
#include "cli/detector_options.h"
#include "data/pair_stream.h"
#include "eval/evaluation.h"
#include "eval/report.h"

namespace motif::cli {

Action register_eval(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "per-task precision/recall of a trained detector on shards");
  auto det = add_detector_options(cmd);
  auto req = std::make_shared<eval::EvalRequest>();
  auto threshold = std::make_shared<double>(-1.0);
  cmd->add_option("--shards", req->shards, "shard folder (motif build-shards)")->required();
  cmd->add_option("--split", req->split, "val or test")->default_val("val");
  cmd->add_option("--threshold", *threshold, "decide 1 when P(1) >= T (default: argmax)");
  cmd->add_option("--out", req->out_dir, "report folder (default: RUN/eval or ./eval)");
  cmd->add_option("--max-items", req->max_items, "evaluate at most this many pairs");
  cmd->add_flag("--shared-prefix,!--no-shared-prefix", req->shared_prefix,
                "score each demo's pairs as one shared-prefix group (default; same scores, faster)");
  auto feature_cache = std::make_shared<std::string>();
  cmd->add_option("--feature-cache", *feature_cache,
                  "cached vision features (motif cache-features): auto, off or require "
                  "(default: the run's data.use_feature_cache, else auto)");
  return [det, req, threshold, feature_cache] {
    auto session = open_detector(*det);
    if (!feature_cache->empty()) {
      session.config.data.use_feature_cache = parse_enum(*feature_cache, data::kFeatureCacheUses, "--feature-cache");
    }
    if (*threshold >= 0) req->threshold = *threshold;
    if (req->out_dir.empty()) req->out_dir = det->run.empty() ? "eval" : det->run + "/eval";
    const auto table = eval::run_evaluation(session, *req);
    std::printf("%s\n", eval::metrics_markdown(table).c_str());
    std::printf("reports: %s/%s.{md,csv,json}, %s/pr_%s.png\n", req->out_dir.c_str(), req->split.c_str(),
                req->out_dir.c_str(), req->split.c_str());
    // One machine-readable line (scripts/demo.sh reads it); n/a when undefined.
    const auto& sc = table.overall.scores;
    auto v = [](const std::optional<double>& x) { return x ? fmt::format("{:.3f}", *x) : std::string("n/a"); };
    std::printf("summary: split %s precision %s recall %s f1 %s n %lld\n", req->split.c_str(),
                v(sc.precision).c_str(), v(sc.recall).c_str(), v(sc.f1).c_str(),
                static_cast<long long>(table.overall.counts.n()));
  };
}

}  // namespace motif::cli
