// motif build-shards --manifest FILE [--manifest FILE ...] --root DIR --out DIR
//                    --representation traj|raw|flow|storyboard-2|storyboard-4|storyboard-9
//                    [--negatives 10] [--image-size 336]
// motif build-shards --llava-json FILE [--llava-json FILE ...] [--image-folder DIR] --out DIR
//                    [--representation R] [--split train]
#include <memory>

#include "cli/commands.h"
#include "data/build_shards.h"
#include "data/llava_shards.h"
#include "data/model_embedders.h"
#include "common/error.h"

namespace motif::cli {

Action register_build_shards(CLI::App& app) {
  auto* cmd = app.add_subcommand("build-shards", "render representations and write HDF5 shards");
  auto o = std::make_shared<data::BuildShardsOptions>();
  auto agent = std::make_shared<std::string>();
  auto category = std::make_shared<std::string>();
  auto llava = std::make_shared<data::LlavaShardsOptions>();
  auto* manifest = cmd->add_option("--manifest", o->manifests,
                                   "manifest (JSON/JSONL) or MotIF-1K *_motion_data_info.json; repeatable");
  auto* llava_json = cmd->add_option("--llava-json", llava->files,
                                     "LLaVA conversation JSON (e.g. MotIF-1K annotations/cotrain/*.json): its "
                                     "pre-rendered images and labelled pairs as they are; repeatable");
  manifest->excludes(llava_json);
  cmd->add_option("--image-folder", llava->image_folder,
                  "--llava-json: LLaVA's --image_folder, the folder its image paths are under (default: the "
                  "JSON's folder)");
  auto question = std::make_shared<std::string>("motif");
  cmd->add_option("--question", *question, "--llava-json: the question template to parse (motif|fixture)")
      ->capture_default_str();
  cmd->add_option("--root", o->root, "folder the manifest paths are relative to (--manifest)");
  cmd->add_option("--out", o->out, "output shard folder")->required();
  auto representation = std::make_shared<std::string>();
  cmd->add_option("--representation", *representation,
                  "traj|raw|flow|storyboard-2|storyboard-4|storyboard-9 (default: traj; with --llava-json "
                  "inferred from the image folders)");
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
  add_force_flag(cmd, o->force);
  add_follow_symlinks_flag(cmd);
  cmd->add_option("--agent", *agent, "MotIF-1K files: human|robot (default: from the file name)");
  cmd->add_option("--category", *category,
                  "MotIF-1K files: task category (default: from the task instruction)");
  cmd->add_option("--split", o->defaults.split, "split for entries that have none")
      ->capture_default_str();
  auto split_from = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--split-file", o->splits.split_files,
                  "--manifest: JSON {\"<split>\": [\"<demo id>\", ...]} assigning demos to splits; repeatable");
  cmd->add_option("--split-from", *split_from,
                  "--manifest: SPLIT=FILE: demos whose images a LLaVA JSON or model_vqa question JSONL names get "
                  "SPLIT (the paper's splits from its evaluation files); repeatable");
  cmd->add_option("--val-fraction", o->splits.val_fraction, "--manifest: seeded share of each agent's other demos for val");
  cmd->add_option("--test-fraction", o->splits.test_fraction, "--manifest: seeded share for test");
  cmd->add_option("--split-agents", o->splits.fraction_agents, "agents the fractions split (default: human robot)")
      ->delimiter(',');
  cmd->add_option("--split-seed", o->splits.seed, "seed of the fraction split")->capture_default_str();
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
  return [o, llava, question, representation, negative_pool, agent, category, embed, manifest, llava_json,
          split_from] {
    for (const auto& text : *split_from) o->splits.split_from.push_back(data::parse_split_from(text));
    if (manifest->count() == 0 && llava_json->count() == 0) {
      throw ConfigError("build-shards: give --manifest FILE (demos to render) or --llava-json FILE (LLaVA pairs)");
    }
    if (llava_json->count() > 0) {
      llava->out = o->out;
      llava->representation = *representation;
      llava->image_size = o->image_size;
      llava->demos_per_shard = o->demos_per_shard;
      llava->strict = o->strict;
      llava->force = o->force;
      llava->defaults.split = o->defaults.split;
      if (!agent->empty()) llava->defaults.agent = *agent;
      if (!category->empty()) llava->defaults.category = *category;
      llava->question = parse_enum(*question, processor::kQuestionTemplates, "build-shards: --question");
      data::build_shards_from_llava(*llava);
      return;
    }
    if (o->root.empty()) throw ConfigError("build-shards: --manifest needs --root (the folder its paths are under)");
    if (!representation->empty()) o->representation = *representation;
    o->negative_pool = parse_enum(*negative_pool, data::kNegativePoolScopes, "build-shards: --negative-pool");
    if (!agent->empty()) o->defaults.agent = *agent;
    if (!category->empty()) o->defaults.category = *category;
    if (!embed->model.empty()) {
      (void)data::shard_output(o->out, o->force, {});  // before minutes of model loading
      auto e = data::load_model_embedders(embed->model, embed->config, embed->tokenizer);
      o->frame_embedder = e.frames;
      o->text_embedder = e.texts;
    }
    data::build_shards(*o);
  };
}

}  // namespace motif::cli
