#include "sweep/sweep_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>
#include <tuple>

#include "common/error.h"
#include "common/yaml_reader.h"
#include "data/representation.h"
#include "eval/report.h"

namespace motif::sweep {
namespace {

SweepManifest read_manifest_entry(const YAML::Node& n, const std::string& file, const std::string& prefix) {
  SweepManifest m;
  if (n.IsScalar()) {
    m.path = n.Scalar();
    return m;
  }
  YamlReader r(n, file, prefix);
  r.get("path", m.path);
  std::string split, agent, category;
  r.get("split", split);
  r.get("agent", agent);
  r.get("category", category);
  r.reject_unknown();
  if (m.path.empty()) r.fail("path", "the manifest file is required");
  if (!split.empty()) m.split = split;
  if (!agent.empty()) {
    if (agent != "human" && agent != "robot") r.fail("agent", "expected human or robot");
    m.agent = agent;
  }
  if (!category.empty()) m.category = category;
  return m;
}

SweepCellSpec read_cell(const YAML::Node& n, const std::string& file, const std::string& prefix) {
  YamlReader r(n, file, prefix);
  SweepCellSpec c;
  if (!n["human"]) r.fail("human", "say whether the cell trains on the human demos (true or false)");
  r.get("human", c.human);
  const YAML::Node robot = r.child("robot");
  r.reject_unknown();
  if (!robot || robot.IsNull()) r.fail("robot", "give the number of robot demos (0, 20, ...) or all");
  if (robot.IsScalar() && robot.Scalar() == "all") {
    c.robot.reset();
  } else {
    int v = -1;
    try {
      v = robot.as<int>();
    } catch (const YAML::Exception&) {
      r.fail("robot", fmt::format("expected a number of robot demos or all, got \"{}\"",
                                  robot.IsScalar() ? robot.Scalar() : "<non-scalar>"));
    }
    if (v < 0) r.fail("robot", fmt::format("must be >= 0, got {}", v));
    c.robot = v;
  }
  if (!c.human && c.robot && *c.robot == 0) r.fail("robot", "a robot-only cell needs robot demos (> 0)");
  return c;
}

void check_representation(YamlReader& r, const char* key, const std::string& name) {
  try {
    data::Representation::parse(name);
  } catch (const Error& e) {
    r.fail(key, fmt::format("unknown representation \"{}\" (expected raw, storyboard-2/4/9, flow or traj)", name));
  }
}

}  // namespace

SweepConfig sweep_config_from_yaml(const YAML::Node& root, const std::string& file) {
  SweepConfig c;
  c.source_file = file;
  YamlReader top(root, file, "");
  top.get_enum("kind", c.kind, kSweepKinds);
  top.get("out", c.out);

  const YAML::Node data = top.child("data");
  if (!data) top.fail("data", "the data source is required (data.manifests + data.root, or data.synth)");
  {
    YamlReader r(data, file, "data.");
    const YAML::Node manifests = r.child("manifests");
    r.get("root", c.data.root);
    const YAML::Node synth = r.child("synth");
    r.reject_unknown();
    if (manifests && !manifests.IsNull()) {
      if (!manifests.IsSequence()) r.fail("manifests", "expected a list of manifest files");
      for (size_t i = 0; i < manifests.size(); ++i) {
        c.data.manifests.push_back(
            read_manifest_entry(manifests[i], file, fmt::format("data.manifests[{}].", i)));
      }
    }
    if (synth && !synth.IsNull()) {
      YamlReader s(synth, file, "data.synth.");
      SweepSynth sy;
      s.get("human", sy.human);
      s.get("robot", sy.robot);
      s.get("seed", sy.seed);
      s.get("frame_size", sy.frame_size);
      s.get("frames", sy.frames);
      s.reject_unknown();
      if (sy.human < 0 || sy.robot < 0 || sy.human + sy.robot == 0) s.fail("human", "need some demos (human, robot >= 0)");
      c.data.synth = sy;
    }
    if (c.data.synth && !c.data.manifests.empty()) {
      r.fail("synth", "give either data.manifests (+ data.root) or data.synth, not both");
    }
    if (!c.data.synth && c.data.manifests.empty()) {
      r.fail("manifests", "give data.manifests (+ data.root) or data.synth");
    }
    if (!c.data.manifests.empty() && c.data.root.empty()) {
      r.fail("root", "the folder the manifest paths are relative to is required");
    }
  }

  if (auto n = top.child("shards")) {
    YamlReader r(n, file, "shards.");
    r.get("representation", c.shards.representation);
    r.get("negatives", c.shards.negatives);
    r.get("image_size", c.shards.image_size);
    r.get_enum("negative_pool", c.shards.negative_pool, data::kNegativePoolScopes);
    r.get("demos_per_shard", c.shards.demos_per_shard);
    r.get("max_video_frames", c.shards.max_video_frames);
    r.reject_unknown();
    if (c.kind == SweepKind::kRepresentations && n["representation"]) {
      r.fail("representation", "kind representations takes the list 'representations' instead");
    }
    check_representation(r, "representation", c.shards.representation);
    if (c.shards.negatives < 0) r.fail("negatives", "must be >= 0");
    if (c.shards.image_size < 16) r.fail("image_size", "must be >= 16");
    if (c.shards.demos_per_shard < 1) r.fail("demos_per_shard", "must be >= 1");
  }

  top.get("representations", c.representations);
  if (c.kind == SweepKind::kRepresentations) {
    if (c.representations.empty()) c.representations = eval::representation_names();
    std::set<std::string> seen;
    for (const auto& rep : c.representations) {
      check_representation(top, "representations", rep);
      if (!seen.insert(rep).second) top.fail("representations", fmt::format("\"{}\" listed twice", rep));
    }
  } else if (!c.representations.empty()) {
    top.fail("representations", "only for kind: representations (cotrain uses shards.representation)");
  }

  const YAML::Node run = top.child("run");
  if (!run) top.fail("run", "the base training config is required (run.config)");
  {
    YamlReader r(run, file, "run.");
    r.get("config", c.run.config);
    const YAML::Node overrides = r.child("overrides");
    r.reject_unknown();
    if (c.run.config.empty()) r.fail("config", "the base training config file is required");
    if (overrides && !overrides.IsNull()) {
      if (!overrides.IsMap()) r.fail("overrides", "expected a mapping of training config keys");
      YAML::Emitter e;
      e << overrides;
      c.run.overrides = e.c_str();
    }
  }

  const YAML::Node cells = top.child("cells");
  if (c.kind == SweepKind::kCotrain) {
    if (!cells || !cells.IsSequence() || cells.size() == 0) {
      top.fail("cells", "expected a non-empty list of {human: true|false, robot: N|all}");
    }
    for (size_t i = 0; i < cells.size(); ++i) {
      c.cells.push_back(read_cell(cells[i], file, fmt::format("cells[{}].", i)));
      for (size_t k = 0; k < i; ++k) {
        if (c.cells[k].human == c.cells[i].human && c.cells[k].robot == c.cells[i].robot) {
          top.fail("cells", fmt::format("cells[{}] and cells[{}] are the same cell ({})", k, i,
                                        cell_display_name(c.cells[i])));
        }
      }
    }
    sort_cells_paper_order(c.cells);
  } else if (cells) {
    top.fail("cells", "only for kind: cotrain (a representation sweep trains every cell on all data)");
  }

  top.get("seeds", c.seeds);
  if (c.seeds.empty()) top.fail("seeds", "give at least one training seed");
  for (size_t i = 0; i < c.seeds.size(); ++i) {
    for (size_t k = 0; k < i; ++k) {
      if (c.seeds[i] == c.seeds[k]) top.fail("seeds", fmt::format("seed {} listed twice", c.seeds[i]));
    }
  }
  top.get("subset_seed", c.subset_seed);

  if (auto n = top.child("eval")) {
    YamlReader r(n, file, "eval.");
    r.get("val_split", c.eval.val_split);
    r.get("test_split", c.eval.test_split);
    r.get_enum("adapter", c.eval.adapter, kAdapterChoices);
    r.get("batch_size", c.eval.batch_size);
    r.get("max_items", c.eval.max_items);
    r.reject_unknown();
    if (c.eval.batch_size < 1) r.fail("batch_size", "must be >= 1");
    if (c.eval.max_items < 0) r.fail("max_items", "must be >= 0");
    if (c.eval.val_split.empty() || c.eval.test_split.empty()) r.fail("val_split", "split names must not be empty");
  }
  top.reject_unknown();
  if (c.out.empty()) {
    throw ConfigError(fmt::format("{}: out: the sweep folder is required (out: DIR or motif sweep --out DIR)", file));
  }
  return c;
}

SweepConfig load_sweep_config(const std::string& path, const std::vector<std::string>& overrides) {
  YAML::Node root = load_yaml_file(path, "sweep config");
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  for (const auto& o : overrides) apply_yaml_override(root, o);
  return sweep_config_from_yaml(root, path);
}

void sort_cells_paper_order(std::vector<SweepCellSpec>& cells) {
  const auto key = [](const SweepCellSpec& c) {
    const bool human_only = c.human && c.robot && *c.robot == 0;
    const int group = human_only ? 0 : (c.human ? 2 : 1);
    const int64_t n = c.robot ? *c.robot : INT64_MAX;
    return std::make_tuple(group, n);
  };
  std::stable_sort(cells.begin(), cells.end(),
                   [&](const SweepCellSpec& a, const SweepCellSpec& b) { return key(a) < key(b); });
}

std::string cell_display_name(const SweepCellSpec& c) {
  if (c.human && c.robot && *c.robot == 0) return "human only";
  const std::string n = c.robot ? std::to_string(*c.robot) : "all";
  return (c.human ? "human + robot " : "robot only ") + n;
}

std::string cell_folder_name(const SweepCellSpec& c) {
  if (c.human && c.robot && *c.robot == 0) return "human-only";
  const std::string n = c.robot ? std::to_string(*c.robot) : "all";
  return (c.human ? "human-robot-" : "robot-only-") + n;
}

}  // namespace motif::sweep
