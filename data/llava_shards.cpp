#include "data/llava_shards.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <regex>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "data/representation.h"
#include "data/shard_folder_writer.h"
#include "data/square_image.h"
#include "data/text_similarity.h"
#include "data/video_frames.h"

namespace motif::data {
namespace fs = std::filesystem;

namespace {

// The entries of one image: one demo's group of pairs.
struct ImageGroup {
  std::string image_path, agent, demo_id, category, split, source;
  std::vector<LabeledQuestion> questions;
};

void validate(const LlavaShardsOptions& o) {
  if (o.files.empty()) throw ConfigError("build-shards: at least one --llava-json is required");
  for (const auto& f : o.files) {
    if (!fs::is_regular_file(f)) throw ConfigError(fmt::format("build-shards: --llava-json {}: no such file", f));
  }
  if (!o.image_folder.empty() && !fs::is_directory(o.image_folder)) {
    throw ConfigError(fmt::format("build-shards: --image-folder '{}' is not a folder", o.image_folder));
  }
  if (o.image_size < 16 || o.image_size > 4096) {
    throw ConfigError(fmt::format("build-shards: --image-size {} outside [16, 4096]", o.image_size));
  }
  if (o.demos_per_shard < 1) throw ConfigError("build-shards: --demos-per-shard must be >= 1");
  if (!o.representation.empty()) (void)Representation::parse(o.representation);
}

std::vector<ImageGroup> read_groups(const LlavaShardsOptions& o, nlohmann::json& skipped, int64_t& inexact) {
  std::vector<ImageGroup> groups;
  std::map<std::string, size_t> by_image;
  LlavaReadOptions ro;
  ro.image_folder = o.image_folder;
  ro.question = o.question;
  ro.strict = o.strict;
  for (const auto& file : o.files) {
    const auto report = read_llava_conversations(file, ro, [&](LabeledQuestion&& q) {
      auto [it, fresh] = by_image.emplace(q.image_path, groups.size());
      if (fresh) {
        ImageGroup g;
        g.image_path = q.image_path;
        g.source = q.source;
        g.agent = o.defaults.agent.value_or(agent_of_image(q.image, q.id));
        if (g.agent.empty()) {
          throw DataError(fmt::format("{}: cannot tell the agent from the image path \"{}\" or the id; pass "
                                      "--agent human|robot", q.source, q.image));
        }
        if (!is_valid_agent(g.agent)) throw DataError(fmt::format("--agent: expected human or robot, got \"{}\"", g.agent));
        g.demo_id = demo_id_of_image(g.agent, q.image);
        g.category = o.defaults.category.value_or(category_from_instruction(q.task));
        g.split = o.defaults.split;
        groups.push_back(std::move(g));
      }
      groups[it->second].questions.push_back(std::move(q));
    });
    log_read_report(file, report);
    inexact += report.inexact;
    for (const auto& [id, reason] : report.skipped) skipped.push_back({{"id", id}, {"file", file}, {"reason", reason}});
  }
  std::map<std::string, const ImageGroup*> by_demo;
  for (const auto& g : groups) {
    auto [it, fresh] = by_demo.emplace(g.demo_id, &g);
    if (!fresh) {
      throw DataError(fmt::format("demo id {} names two images: {} ({}) and {} ({}); give each demo one image "
                                  "per run", g.demo_id, it->second->image_path, it->second->source, g.image_path,
                                  g.source));
    }
    if (g.category == "unknown") {
      log_warn("demo {}: no category keyword in \"{}\"; category \"unknown\" (pass --category)", g.demo_id,
               g.questions.front().task);
    }
  }
  return groups;
}

std::string infer_representation(const std::vector<ImageGroup>& groups) {
  std::string found, first_image;
  for (const auto& g : groups) {
    const std::string rep = representation_of_release_folder(g.image_path);
    if (rep.empty()) {
      throw ConfigError(fmt::format("build-shards: cannot tell the representation of {} from its folder; pass "
                                    "--representation traj|raw|flow|storyboard-2|storyboard-4|storyboard-9",
                                    g.image_path));
    }
    if (found.empty()) {
      found = rep;
      first_image = g.image_path;
    } else if (rep != found) {
      throw ConfigError(fmt::format("build-shards: the images hold two representations: {} ({}) and {} ({}); "
                                    "one shard folder holds one", found, first_image, rep, g.image_path));
    }
  }
  return found;
}

}  // namespace

std::string representation_of_release_folder(const std::string& image) {
  static const std::regex storyboard(R"(storyboard_key(\d+)(_trajviz)?)");
  for (const auto& part : fs::path(image).parent_path()) {
    const std::string s = part.string();
    std::smatch m;
    if (s == "last_frame_trajviz") return "traj";
    if (s == "last_frame_raw") return "raw";
    if (s == "opticalflow") return "flow";
    if (std::regex_match(s, m, storyboard)) {
      const std::string n = m[1].str();
      if (n == "2" || n == "4" || n == "9") return "storyboard-" + n;
      throw ConfigError(fmt::format("build-shards: {}: a {}-frame storyboard; this program's representations "
                                    "are storyboard-2, -4 and -9", image, n));
    }
  }
  return "";
}

BuildShardsSummary build_shards_from_llava(const LlavaShardsOptions& o) {
  std::vector<std::string> inputs = o.files;
  inputs.push_back(o.image_folder);
  validate(o);
  const auto target = shard_output(o.out, o.force, inputs);
  const auto t0 = std::chrono::steady_clock::now();
  nlohmann::json skipped_entries = nlohmann::json::array();  // unusable entries of the files, by id
  int64_t inexact = 0;
  auto groups = read_groups(o, skipped_entries, inexact);
  if (groups.empty()) throw DataError(fmt::format("build-shards: no usable entry in {}", fmt::join(o.files, ", ")));
  const std::string rep = o.representation.empty() ? infer_representation(groups)
                                                   : Representation::parse(o.representation).name();
  std::stable_sort(groups.begin(), groups.end(), [](const ImageGroup& a, const ImageGroup& b) { return a.split < b.split; });

  // Each negative's TF-IDF similarity to its image's positive, over every description read.
  std::vector<std::string> motions;
  std::map<std::string, size_t> motion_row;
  for (const auto& g : groups) {
    for (const auto& q : g.questions) {
      if (motion_row.emplace(q.motion, motions.size()).second) motions.push_back(q.motion);
    }
  }
  const auto embeddings = tfidf_embeddings(motions);
  int max_negatives = 0, without_positive = 0;
  for (const auto& g : groups) {
    const auto positives = std::count_if(g.questions.begin(), g.questions.end(), [](auto& q) { return q.label == 1; });
    max_negatives = std::max(max_negatives, static_cast<int>(g.questions.size() - positives));
    if (positives == 0) ++without_positive;
  }
  if (without_positive > 0) log_warn("build-shards: {} images have no positive pair (similarity recorded as 0)", without_positive);

  ShardHeader header;
  header.representation = rep;
  header.image_size = o.image_size;
  header.negatives = max_negatives;
  header.created_by = "motif build-shards --llava-json";
  BuildShardsSummary s;
  const fs::path out = fs::absolute(o.out).lexically_normal();
  write_output_folder(target, [&](const std::string& tmp) {
    ShardFolderWriter writer(tmp, header, o.demos_per_shard, groups.size());
    for (const auto& g : groups) {
      cv::Mat image;
      try {
        image = resize_square(read_rgb_image(g.image_path), o.image_size);
      } catch (const DataError& e) {
        if (o.strict) throw;
        writer.skip(g.demo_id, e.what());
        continue;
      }
      const LabeledQuestion* positive = nullptr;
      for (const auto& q : g.questions) {
        if (q.label == 1 && !positive) positive = &q;
      }
      std::vector<PairInfo> pairs;
      for (const auto& q : g.questions) {
        PairInfo p;
        p.task = q.task;
        p.motion = q.motion;
        p.category = g.category;
        p.agent = g.agent;
        p.demo_id = g.demo_id;
        p.split = g.split;
        p.label = q.label;
        p.similarity = positive ? static_cast<float>(row_similarity(
                                      embeddings, static_cast<Eigen::Index>(motion_row.at(q.motion)),
                                      static_cast<Eigen::Index>(motion_row.at(positive->motion))))
                                : 0.f;
        pairs.push_back(std::move(p));
      }
      writer.add_group(image, g.demo_id, g.split, pairs);
      ++s.demos;
    }
    writer.finish();
    s.shards = writer.shard_count();
    s.pairs = writer.pairs();
    s.skipped = writer.skipped_count();
    if (s.demos == 0) throw DataError("build-shards: no image could be read; nothing written");
    std::vector<std::string> files;
    for (const auto& f : o.files) files.push_back(fs::absolute(f).lexically_normal().string());
    nlohmann::json index = {{"schema_version", kShardSchemaVersion},
                            {"representation", rep},
                            {"image_size", o.image_size},
                            {"negatives", max_negatives},
                            {"text_similarity", header.text_similarity},
                            {"created_by", header.created_by},
                            {"llava_json", files},
                            {"image_folder", o.image_folder.empty() ? std::string() : fs::absolute(o.image_folder).string()},
                            {"question", enum_name(o.question, processor::kQuestionTemplates)},
                            {"questions_worded_otherwise", inexact},
                            {"shards", writer.shards()},
                            {"skipped", writer.skipped()},
                            {"skipped_entries", skipped_entries}};
    write_text_atomically((fs::path(tmp) / "index.json").string(), index.dump(2) + "\n");
  });
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("build-shards: {} images ({} skipped), {} pairs, {} shards, representation {} in {:.1f} s -> {}", s.demos,
           s.skipped, s.pairs, s.shards, rep, s.seconds, out.string());
  return s;
}

}  // namespace motif::data
