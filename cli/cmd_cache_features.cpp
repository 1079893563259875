// motif cache-features --shards DIR (--model M [--config C] [--vision V] | --run RUN [--best] |
//                       --config RUN_CONFIG [--set k=v ...]) [--dtype auto|bf16|f32] [--batch N]
//                      [--threads N] [--force]
// Stores the frozen vision tower's features of every shard image in the shards (docs/shards.md,
// /features/vision_features) so `motif train` / `motif eval` skip the tower.
#include <cstdio>

#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "kernels/threads.h"
#include "train/feature_cache.h"
#include "train/session.h"
#include "weights/checkpoint.h"

namespace motif::cli {

Action register_cache_features(CLI::App& app) {
  auto* cmd = app.add_subcommand("cache-features",
                                 "store the frozen vision tower's features of every image in the shards");
  struct Args {
    std::string shards, model, config, vision, run;
    std::vector<std::string> sets;
    bool best = false;
    int threads = 0;
    train::CacheFeaturesOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--shards", a->shards, "shard folder (motif build-shards); shards are rewritten in place")
      ->required();
  cmd->add_option("--model", a->model, "base weights (file or checkpoint folder), as motif eval --model");
  cmd->add_option("--config", a->config,
                  "with --model: its model config; alone: a training YAML (the tower its run would use)");
  cmd->add_option("--vision", a->vision, "with --model: separate CLIP checkpoint");
  cmd->add_option("--run", a->run, "a run folder (its vision weights, as motif eval --run loads them)");
  cmd->add_flag("--best", a->best, "with --run: RUN/best");
  cmd->add_option("--set", a->sets, "with a training YAML: override a key (repeatable)");
  cmd->add_option("--dtype", a->options.dtype, "stored feature dtype: auto (the tower's; lossless), bf16, f32")
      ->default_val("auto");
  cmd->add_option("--batch", a->options.batch, "images per tower forward")->default_val(16);
  cmd->add_option("--threads", a->threads, "intra-op threads (0: the run's setting, else all cores)");
  cmd->add_flag("--force", a->options.force, "rewrite shards whose cache is already current");
  return [a] {
    const int sources = (!a->model.empty()) + (!a->run.empty()) + (a->model.empty() && !a->config.empty());
    if (sources != 1) {
      throw ConfigError("cache-features: give exactly one of --model M [--config C], --run RUN, "
                        "--config RUN_CONFIG");
    }
    if (a->threads > 0) set_thread_override(a->threads);
    model::Llava model{nullptr};
    std::optional<train::Session> session;
    if (!a->model.empty()) {
      weights::ModelSpec spec;
      spec.weights = a->model;
      spec.config = a->config;
      spec.vision = a->vision;
      model = weights::load_model(spec).model;
      a->options.source = "model " + a->model;
    } else if (!a->run.empty()) {
      session.emplace(train::open_run(a->run, a->best));
      a->options.source = "run " + a->run + (a->best ? " (best)" : "");
    } else {
      // The tower exactly as `motif train` would hold it (train.bf16 casts the frozen tower).
      session.emplace(train::open_session(train::load_train_config(a->config, a->sets)));
      train::select_trainable(*session);
      if (session->config.trainable.vision_tower) {
        log_warn("{} trains the vision tower: motif train will not use this cache (its features change "
                 "every step); it serves evaluation of the untrained model only", a->config);
      }
      a->options.source = "config " + a->config;
    }
    if (session) {
      model = session->model;
    }
    const auto r = train::cache_features(model, a->shards, a->options);
    std::printf("summary: images %lld seconds %.3f images_per_s %.1f shards_written %lld shards_skipped %lld "
                "hash %s dtype %s\n",
                static_cast<long long>(r.images), r.seconds, r.images_per_second(),
                static_cast<long long>(r.shards_written), static_cast<long long>(r.shards_skipped),
                r.vision_hash.c_str(), r.dtype.c_str());
  };
}

}  // namespace motif::cli
