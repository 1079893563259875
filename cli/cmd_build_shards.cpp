// motif build-shards --manifest FILE [--manifest FILE ...] --root DIR --out DIR
//                    --representation traj|raw|flow|storyboard-2|storyboard-4|storyboard-9
//                    [--negatives 10] [--image-size 336]
#include <memory>

#include "cli/commands.h"
#include "data/build_shards.h"
#include "data/model_embedders.h"

namespace motif::cli {

Action register_build_shards(CLI::App& app) {
  auto* cmd = app.add_subcommand("build-shards", "render representations and write HDF5 shards");
  auto o = std::make_shared<data::BuildShardsOptions>();
  auto agent = std::make_shared<std::string>();
  auto category = std::make_shared<std::string>();
  cmd->add_option("--manifest", o->manifests,
                  "manifest (JSON/JSONL) or MotIF-1K *_motion_data_info.json; repeatable")
      ->required();
  cmd->add_option("--root", o->root, "folder the manifest paths are relative to")->required();
  cmd->add_option("--out", o->out, "output shard folder")->required();
  cmd->add_option("--representation", o->representation,
                  "traj|raw|flow|storyboard-2|storyboard-4|storyboard-9")
      ->capture_default_str();
  cmd->add_option("--negatives", o->negatives, "negatives per demo")->capture_default_str();
  cmd->add_option("--image-size", o->image_size, "stored image side")->capture_default_str();
  cmd->add_option("--demos-per-shard", o->demos_per_shard, "demos per shard file")
      ->capture_default_str();
  auto negative_pool = std::make_shared<std::string>("split");
  cmd->add_option("--negative-pool", *negative_pool,
                  "split: negatives from the demo's own split; all: from every split")
      ->capture_default_str();
  cmd->add_option("--max-video-frames", o->max_video_frames,
                  "storyboard/flow read at most this many evenly spaced frames")
      ->capture_default_str();
  cmd->add_flag("--strict", o->strict, "fail on an unreadable demo instead of skipping it");
  cmd->add_option("--agent", *agent, "MotIF-1K files: human|robot (default: from the file name)");
  cmd->add_option("--category", *category,
                  "MotIF-1K files: task category (default: from the task instruction)");
  cmd->add_option("--split", o->defaults.split, "split for entries that have none")
      ->capture_default_str();
  struct Embed {
    std::string model, config, tokenizer;
  };
  auto embed = std::make_shared<Embed>();
  cmd->add_option("--embed-model", embed->model,
                  "LLaVA weights: storyboard keyframes from its CLIP tower, negatives by its token "
                  "embeddings (default: pixel embedding, TF-IDF)");
  cmd->add_option("--embed-config", embed->config, "config for --embed-model (default: beside it)");
  cmd->add_option("--embed-tokenizer", embed->tokenizer,
                  "tokenizer.model for the text embeddings (without it: TF-IDF negatives)");
  return [o, negative_pool, agent, category, embed] {
    o->negative_pool = parse_enum(*negative_pool, data::kNegativePoolScopes, "build-shards: --negative-pool");
    if (!agent->empty()) o->defaults.agent = *agent;
    if (!category->empty()) o->defaults.category = *category;
    if (!embed->model.empty()) {
      auto e = data::load_model_embedders(embed->model, embed->config, embed->tokenizer);
      o->frame_embedder = e.frames;
      o->text_embedder = e.texts;
    }
    data::build_shards(*o);
  };
}

}  // namespace motif::cli
