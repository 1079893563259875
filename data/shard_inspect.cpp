#include "data/shard_inspect.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "data/build_shards.h"
#include "data/shard_reader.h"

namespace motif::data {

ShardStats inspect_shards(const std::string& dir) {
  ShardStats s;
  for (const auto& path : list_shards(dir)) {
    ShardReader r(path);
    const auto& h = r.header();
    if (s.shards == 0) {
      s.schema_version = h.schema_version;
      s.representation = h.representation;
      s.image_size = h.image_size;
    } else if (h.representation != s.representation || h.image_size != s.image_size) {
      throw DataError(fmt::format("{}: representation {} / image size {} differ from the other shards "
                                  "({} / {})", path, h.representation, h.image_size,
                                  s.representation, s.image_size));
    }
    ++s.shards;
    s.images += r.num_images();
    s.pairs += r.num_pairs();
    for (const auto& sp : r.image_splits()) ++s.images_per_split[sp];
    for (const auto& v : r.read_pair_strings("split")) ++s.pairs_per_split[v];
    for (const auto& v : r.read_pair_strings("category")) ++s.pairs_per_category[v];
    for (const auto& v : r.read_pair_strings("agent")) ++s.pairs_per_agent[v];
    for (auto l : r.read_labels()) ++s.pairs_per_label[l ? "positive" : "negative"];
    const auto& f = r.features();
    ++s.feature_caches[f.present ? fmt::format("{} {} [{}, {}]", f.vision_hash, f.dtype, f.tokens, f.dim)
                                 : std::string("none")];
  }
  return s;
}

std::string stats_to_text(const ShardStats& s) {
  std::string out = fmt::format(
      "schema_version {}\nrepresentation {}\nimage_size {}\nshards {}\nimages {}\npairs {}\n",
      s.schema_version, s.representation, s.image_size, s.shards, s.images, s.pairs);
  auto table = [&](const char* title, const std::map<std::string, int64_t>& m) {
    out += fmt::format("{}:\n", title);
    for (const auto& [k, v] : m) out += fmt::format("  {:<24} {:>8}\n", k, v);
  };
  table("images per split", s.images_per_split);
  table("pairs per split", s.pairs_per_split);
  table("pairs per category", s.pairs_per_category);
  table("pairs per agent", s.pairs_per_agent);
  table("pairs per label", s.pairs_per_label);
  table("shards per feature cache (vision hash, dtype, shape)", s.feature_caches);
  return out;
}

std::string stats_to_json(const ShardStats& s) {
  nlohmann::json j = {{"schema_version", s.schema_version}, {"representation", s.representation},
                      {"image_size", s.image_size},         {"shards", s.shards},
                      {"images", s.images},                 {"pairs", s.pairs},
                      {"images_per_split", s.images_per_split},
                      {"pairs_per_split", s.pairs_per_split},
                      {"pairs_per_category", s.pairs_per_category},
                      {"pairs_per_agent", s.pairs_per_agent},
                      {"pairs_per_label", s.pairs_per_label},
                      {"shards_per_feature_cache", s.feature_caches}};
  return j.dump(2) + "\n";
}

}  // namespace motif::data
