#include "data/build_shards.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "data/negatives.h"
#include "data/representation.h"
#include "data/shard_folder_writer.h"

namespace motif::data {
namespace fs = std::filesystem;

std::vector<std::string> list_shards(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DataError(fmt::format("{}: shard folder missing", dir));
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".h5") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw DataError(fmt::format("{}: no *.h5 shards in this folder", dir));
  return out;
}

OutputTarget shard_output(const std::string& out, bool force, const std::vector<std::string>& inputs) {
  if (out.empty()) throw ConfigError("build-shards: --out is required");
  OutputTarget target{out, OutputKind::kShards, inputs, force};
  check_output_folder(target);
  return target;
}

namespace {

void validate(const BuildShardsOptions& o) {
  if (o.manifests.empty()) throw ConfigError("build-shards: at least one --manifest is required");
  if (o.root.empty() || !fs::is_directory(o.root)) {
    throw ConfigError(fmt::format("build-shards: --root '{}' is not a folder", o.root));
  }
  if (o.out.empty()) throw ConfigError("build-shards: --out is required");
  if (o.negatives < 0) throw ConfigError(fmt::format("build-shards: --negatives {} < 0", o.negatives));
  if (o.image_size < 16 || o.image_size > 4096) {
    throw ConfigError(fmt::format("build-shards: --image-size {} outside [16, 4096]", o.image_size));
  }
  if (o.demos_per_shard < 1) throw ConfigError("build-shards: --demos-per-shard must be >= 1");
}

std::vector<std::string> inputs_of(const BuildShardsOptions& o) {
  std::vector<std::string> inputs = o.manifests;
  inputs.push_back(o.root);
  for (const auto& f : o.splits.split_files) inputs.push_back(f);
  for (const auto& [split, file] : o.splits.split_from) inputs.push_back(file);
  return inputs;
}

std::vector<PairInfo> make_pairs(const Demo& d, const NegativePool& pool, int n, int* short_count) {
  std::vector<PairInfo> pairs;
  auto base = [&](const std::string& motion, int label, float sim) {
    PairInfo p;
    p.task = d.task;
    p.motion = motion;
    p.category = d.category;
    p.agent = d.agent;
    p.demo_id = d.id;
    p.split = d.split;
    p.label = label;
    p.similarity = sim;
    return p;
  };
  pairs.push_back(base(d.motion, 1, 1.f));
  const auto negs = pool.choose(d.motion, n);
  if (static_cast<int>(negs.size()) < n) ++*short_count;
  for (const auto& neg : negs) pairs.push_back(base(neg.motion, 0, neg.similarity));
  return pairs;
}

}  // namespace

BuildShardsSummary build_shards(const BuildShardsOptions& o) {
  validate(o);
  const auto target = shard_output(o.out, o.force, inputs_of(o));
  const auto rep = Representation::parse(o.representation);
  std::vector<Demo> demos;
  for (const auto& m : o.manifests) {
    auto part = load_any_manifest(m, o.root, o.defaults);
    log_info("{}: {} demos", m, part.size());
    demos.insert(demos.end(), part.begin(), part.end());
  }
  check_unique_ids(demos);
  apply_split_rules(demos, o.splits);
  for (const auto& d : demos) {
    for (const auto* text : {&d.task, &d.motion}) {
      if (text->size() > kMaxTextBytes) {
        throw DataError(fmt::format("{}: {} of {} bytes (at most {}): \"{:.60}...\"", d.source,
                                    text == &d.task ? "task" : "motion", text->size(), kMaxTextBytes, *text));
      }
    }
    const auto problem = split_name_problem(d.split);
    if (!problem.empty()) throw DataError(fmt::format("{}: {}", d.source, problem));
  }
  // Split-homogeneous shards, demos in manifest order within a split.
  std::stable_sort(demos.begin(), demos.end(),
                   [](const Demo& a, const Demo& b) { return a.split < b.split; });
  std::map<std::string, std::vector<std::string>> pool_text;
  for (const auto& d : demos) pool_text[o.negative_pool == NegativePoolScope::kAll ? "" : d.split].push_back(d.motion);
  std::map<std::string, NegativePool> pools;
  for (const auto& [key, texts] : pool_text) {
    if (!o.text_embedder) {
      pools.emplace(key, NegativePool(texts));
      continue;
    }
    // NegativePool wants rows aligned with its deduplicated, sorted descriptions.
    const auto distinct = NegativePool(texts).descriptions();
    pools.emplace(key, NegativePool(distinct, o.text_embedder(distinct)));
  }

  const fs::path out = fs::absolute(o.out).lexically_normal();
  RenderOptions ro;
  ro.image_size = o.image_size;
  ro.max_video_frames = o.max_video_frames;
  if (o.frame_embedder) ro.embed = o.frame_embedder;
  ShardHeader header;
  header.representation = rep.name();
  header.image_size = o.image_size;
  header.negatives = o.negatives;
  header.created_by = "motif build-shards";
  if (o.text_embedder) header.text_similarity = "llm-token-embedding-mean-cosine";
  BuildShardsSummary s;
  const auto t0 = std::chrono::steady_clock::now();
  int short_count = 0;
  write_output_folder(target, [&](const std::string& tmp) {
    ShardFolderWriter writer(tmp, header, o.demos_per_shard, demos.size());
    for (const Demo& d : demos) {
      cv::Mat img;
      try {
        img = render_representation(d, rep, ro);
      } catch (const DataError& e) {
        if (o.strict) throw;
        writer.skip(d.id, e.what());
        continue;
      }
      const auto& pool = pools.at(o.negative_pool == NegativePoolScope::kAll ? "" : d.split);
      writer.add_group(img, d.id, d.split, make_pairs(d, pool, o.negatives, &short_count));
      ++s.demos;
    }
    writer.finish();
    s.shards = writer.shard_count();
    s.pairs = writer.pairs();
    s.skipped = writer.skipped_count();
    if (s.demos == 0) throw DataError("build-shards: no demo could be rendered; nothing written");
    if (short_count > 0) {
      log_warn("build-shards: {} demos got fewer than {} negatives (too few distinct motion "
               "descriptions in their pool)", short_count, o.negatives);
    }
    nlohmann::json index = {{"schema_version", kShardSchemaVersion},
                            {"representation", rep.name()},
                            {"image_size", o.image_size},
                            {"negatives", o.negatives},
                            {"negative_pool", enum_name(o.negative_pool, kNegativePoolScopes)},
                            {"text_similarity", header.text_similarity},
                            {"created_by", header.created_by},
                            {"manifests", o.manifests},
                            {"split_rules", {{"split_files", o.splits.split_files},
                                             {"split_from", o.splits.split_from},
                                             {"val_fraction", o.splits.val_fraction},
                                             {"test_fraction", o.splits.test_fraction},
                                             {"fraction_agents", o.splits.fraction_agents},
                                             {"seed", o.splits.seed}}},
                            {"shards", writer.shards()},
                            {"skipped", writer.skipped()}};
    write_text_atomically((fs::path(tmp) / "index.json").string(), index.dump(2) + "\n");
  });
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("build-shards: {} demos ({} skipped), {} pairs, {} shards in {:.1f} s ({:.1f} demos/s) -> {}",
           s.demos, s.skipped, s.pairs, s.shards, s.seconds, s.demos / std::max(s.seconds, 1e-9),
           out.string());
  return s;
}

}  // namespace motif::data
