#include "sweep/sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "common/atomic_file.h"
#include "common/folder_lock.h"
#include "common/error.h"
#include "common/install_paths.h"
#include "common/hashing.h"
#include "common/log.h"
#include "common/output_policy.h"
#include "common/yaml_reader.h"
#include "data/build_shards.h"
#include "data/manifest.h"
#include "data/synth.h"
#include "eval/evaluation.h"
#include "eval/in_run_evaluator.h"
#include "sweep/robot_subsets.h"
#include "train/session.h"
#include "train/trainer.h"

namespace motif::sweep {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

std::string hex_hash(const std::string& text) { return hex64(fnv1a64(text)); }

// Everything about the demos that changes what a shard build contains.
std::string demos_fingerprint(const std::vector<data::Demo>& demos) {
  std::string all;
  for (const auto& d : demos) {
    all += fmt::format("{}\x1f{}\x1f{}\x1f{}\x1f{}\x1f{}\x1f{}\x1f{}\x1f", d.id, d.agent, d.category, d.task,
                       d.motion, d.split, d.video, d.last_frame);
    for (const auto& p : d.trajectory) all += fmt::format("{},{};", p.x, p.y);
    all += '\x1e';
  }
  return hex_hash(all);
}

json read_json_file(const std::string& path) {
  try {
    return json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw DataError(fmt::format("{}: invalid JSON ({}); delete it to redo this step", path, e.what()));
  }
}

// ---- data --------------------------------------------------------------------------------------

struct LoadedData {
  std::vector<data::Demo> demos;
  std::string root;
  std::string description;
};

// The demos of the sweep; nullopt on a dry run whose synthetic data does not exist yet.
std::optional<LoadedData> load_data(const SweepConfig& c, const std::string& sweep_dir, bool dry_run) {
  LoadedData out;
  if (c.data.synth) {
    const SweepSynth& s = *c.data.synth;
    const std::string dir = sweep_dir + "/data/synth";
    const std::string marker = sweep_dir + "/data/synth-options.json";
    const json options = {{"human", s.human}, {"robot", s.robot}, {"seed", s.seed},
                          {"frame_size", s.frame_size}, {"frames", s.frames}};
    const bool current = fs::exists(dir + "/manifest.json") && fs::exists(marker) &&
                         read_json_file(marker) == options;
    if (!current) {
      if (dry_run) return std::nullopt;
      fs::create_directories(sweep_dir + "/data");
      log_info("sweep: generating synthetic data ({} human + {} robot demos, seed {}) in {}", s.human, s.robot,
               s.seed, dir);
      data::SynthOptions so;
      so.out = dir;
      so.human = s.human;
      so.robot = s.robot;
      so.seed = s.seed;
      so.frame_size = s.frame_size;
      so.frames = s.frames;
      data::synthesize(so);
      write_text_atomically(marker, options.dump(2) + "\n");
    } else {
      log_info("sweep: synthetic data in {} is up to date", dir);
    }
    out.root = dir;
    out.demos = data::load_manifest(dir + "/manifest.json", dir);
    out.description = fmt::format("`motif synth` {} human + {} robot demos (seed {}, {} px, {} frames)", s.human,
                                  s.robot, s.seed, s.frame_size, s.frames);
    return out;
  }
  std::vector<std::string> names;
  for (const auto& m : c.data.manifests) {
    data::ManifestDefaults d;
    if (m.split) d.split = *m.split;
    d.agent = m.agent;
    d.category = m.category;
    auto part = data::load_any_manifest(m.path, c.data.root, d);
    log_info("sweep: {}: {} demos", m.path, part.size());
    out.demos.insert(out.demos.end(), part.begin(), part.end());
    names.push_back("`" + m.path + "`" + (m.split ? " (split " + *m.split + ")" : ""));
  }
  data::check_unique_ids(out.demos);
  out.root = c.data.root;
  out.description = fmt::format("manifests {} under `{}`", fmt::join(names, ", "), c.data.root);
  return out;
}

// ---- cells and shards --------------------------------------------------------------------------

struct CellPlan {
  std::string name;
  std::string folder;  // under SWEEP/cells/
  std::string representation;
  CellSelection selection;
  std::vector<data::Demo> demos;  // training subset + every demo of the other splits
  CellCounts counts;
  bool trains_on_full = false;    // its demos are every demo: train on shards/<representation>
  std::string train_shards;
  std::string eval_shards;
  std::string train_fingerprint;  // shard_fingerprint of the two builds
  std::string eval_fingerprint;
};

json shard_options_json(const SweepShards& s, const std::string& representation) {
  return {{"representation", representation}, {"negatives", s.negatives}, {"image_size", s.image_size},
          {"negative_pool", enum_name(s.negative_pool, data::kNegativePoolScopes)}, {"demos_per_shard", s.demos_per_shard},
          {"max_video_frames", s.max_video_frames}};
}

// What a shard build is made of; equal fingerprints mean equal shards.
std::string shard_fingerprint(const std::vector<data::Demo>& demos, const SweepShards& s,
                              const std::string& representation) {
  return hex_hash(json{{"options", shard_options_json(s, representation)}, {"demos", demos_fingerprint(demos)}}.dump());
}

// Builds `out_dir` from `demos` unless it already holds a build with this fingerprint (recorded in
// `<out_dir>.json` after the build). Writes the demos to `manifest_path` first.
void ensure_shards(const std::string& out_dir, const std::string& manifest_path, const std::vector<data::Demo>& demos,
                   const std::string& root, const SweepShards& s, const std::string& representation) {
  const std::string marker = out_dir + ".json";
  const std::string fingerprint = shard_fingerprint(demos, s, representation);
  if (fs::exists(out_dir + "/index.json") && fs::exists(marker) &&
      read_json_file(marker).value("fingerprint", "") == fingerprint) {
    log_info("sweep: shards {} are up to date ({} demos)", out_dir, demos.size());
    return;
  }
  fs::create_directories(fs::path(out_dir).parent_path());
  fs::create_directories(fs::path(manifest_path).parent_path());
  data::write_manifest(manifest_path, root, demos);
  data::BuildShardsOptions o;
  o.manifests = {manifest_path};
  o.root = root;
  o.out = out_dir;
  o.representation = representation;
  o.negatives = s.negatives;
  o.image_size = s.image_size;
  o.negative_pool = s.negative_pool;
  o.demos_per_shard = s.demos_per_shard;
  o.max_video_frames = s.max_video_frames;
  log_info("sweep: building {} shards of {} demos in {}", representation, demos.size(), out_dir);
  data::build_shards(o);
  write_text_atomically(marker, json{{"fingerprint", fingerprint},
                                     {"demos", demos.size()},
                                     {"options", shard_options_json(s, representation)}}
                                        .dump(2) +
                                    "\n");
}

std::vector<CellPlan> plan_cells(const SweepConfig& c, const std::string& sweep_dir,
                                 const std::vector<data::Demo>* demos, const std::string& train_split) {
  std::vector<CellPlan> cells;
  const auto add = [&](const std::string& name, const std::string& folder, const std::string& rep,
                       const CellSelection& sel) {
    CellPlan p;
    p.name = name;
    p.folder = folder;
    p.representation = rep;
    p.selection = sel;
    if (demos) {
      try {
        p.demos = select_cell_demos(*demos, sel, train_split, c.subset_seed, &p.counts);
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("{}: cell '{}': {}", c.source_file, name, e.what()));
      }
      p.trains_on_full = p.demos.size() == demos->size();
      p.train_fingerprint = shard_fingerprint(p.demos, c.shards, rep);
      p.eval_fingerprint = shard_fingerprint(*demos, c.shards, rep);
    }
    p.eval_shards = sweep_dir + "/shards/" + rep;
    p.train_shards = p.trains_on_full ? p.eval_shards : sweep_dir + "/cells/" + folder + "/shards";
    cells.push_back(std::move(p));
  };
  if (c.kind == SweepKind::kCotrain) {
    for (const auto& cell : c.cells) {
      add(cell_display_name(cell), cell_folder_name(cell), c.shards.representation, {cell.human, cell.robot});
    }
  } else {
    for (const auto& rep : c.representations) add(rep, rep, rep, {true, std::nullopt});
  }
  if (c.kind == SweepKind::kCotrain && demos) {
    // Two cells on one point of the sweep plot (e.g. "robot only all" = "robot only 100").
    for (size_t i = 0; i < cells.size(); ++i) {
      for (size_t k = 0; k < i; ++k) {
        const bool same = cells[i].selection.human == cells[k].selection.human &&
                          cells[i].counts.robot_train == cells[k].counts.robot_train;
        if (same) {
          throw ConfigError(fmt::format("{}: cells: '{}' and '{}' train on the same demos ({} robot demos)",
                                        c.source_file, cells[k].name, cells[i].name, cells[i].counts.robot_train));
        }
      }
    }
  }
  return cells;
}

void check_splits(const SweepConfig& c, const std::vector<data::Demo>& demos, const std::string& train_split) {
  std::map<std::string, int> per_split;
  for (const auto& d : demos) ++per_split[d.split];
  const auto need = [&](const std::string& split, const std::string& key) {
    if (!per_split.count(split)) {
      std::vector<std::string> have;
      for (const auto& [name, n] : per_split) have.push_back(fmt::format("{} ({})", name, n));
      throw ConfigError(fmt::format("{}: {}: the data has no demos in split '{}' (it has: {})", c.source_file, key,
                                    split, fmt::join(have, ", ")));
    }
  };
  need(train_split, "run.config data.train_split");
  need(c.eval.val_split, "eval.val_split");
  need(c.eval.test_split, "eval.test_split");
}

// ---- training config of one run ----------------------------------------------------------------

YAML::Node load_yaml(const std::string& path, const std::string& what) {
  YAML::Node n = load_yaml_file(path, what);
  return n.IsMap() ? n : YAML::Node(YAML::NodeType::Map);
}

void merge_yaml(YAML::Node target, const YAML::Node& source) {
  for (const auto& kv : source) {
    const auto key = kv.first.as<std::string>();
    YAML::Node existing = target[key];
    if (kv.second.IsMap() && existing && existing.IsMap()) {
      merge_yaml(existing, kv.second);
    } else {
      target[key] = kv.second;
    }
  }
}

void set_yaml(YAML::Node root, const std::string& section, const std::string& key, const YAML::Node& value) {
  YAML::Node s = root[section];
  if (!s || !s.IsMap()) {
    root[section] = YAML::Node(YAML::NodeType::Map);
    s = root[section];
  }
  s[key] = value;
}

// The base config with the sweep's overrides; `shards`, `run_dir` and `seed` set when given.
train::TrainConfig base_train_config(const SweepConfig& c, const std::string& shards, const std::string& run_dir,
                              std::optional<uint64_t> seed) {
  YAML::Node root = load_yaml(c.run.config, "training config (run.config of " + c.source_file + ")");
  if (!c.run.overrides.empty()) merge_yaml(root, YAML::Load(c.run.overrides));
  if (!shards.empty()) set_yaml(root, "data", "shards", YAML::Node(shards));
  if (!run_dir.empty()) set_yaml(root, "output", "dir", YAML::Node(run_dir));
  if (seed) set_yaml(root, "train", "seed", YAML::Node(*seed));
  try {
    auto config = train::train_config_from_yaml(root, c.run.config);
    // The sweep's own shard and run folders are given as the sweep computed them (working directory).
    std::vector<std::string> given;
    if (!shards.empty()) given.push_back("data.shards");
    if (!run_dir.empty()) given.push_back("output.dir");
    train::resolve_config_paths(config, resolve_shipped(c.run.config), given);
    return config;
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{} (the base training config of sweep {}, with its run.overrides)", e.what(),
                                  c.source_file));
  }
}

// ---- one (cell, seed) --------------------------------------------------------------------------

struct RunPlan {
  const CellPlan* cell = nullptr;
  uint64_t seed = 0;
  std::string dir;
  train::TrainConfig config;
  std::string fingerprint;
};

std::string run_fingerprint(const SweepConfig& c, const CellPlan& cell, const train::TrainConfig& tc) {
  const json j = {{"train_config", train::to_yaml(tc)},
                  {"train_shards", cell.train_fingerprint},
                  {"eval_shards", cell.eval_fingerprint},
                  {"eval", {{"val_split", c.eval.val_split}, {"test_split", c.eval.test_split},
                            {"adapter", enum_name(c.eval.adapter, kAdapterChoices)}, {"batch_size", c.eval.batch_size},
                            {"max_items", c.eval.max_items}}}};
  return hex_hash(j.dump());
}

bool has_checkpoint(const std::string& run_dir) {
  const fs::path root = fs::path(run_dir) / "checkpoints";
  if (!fs::is_directory(root)) return false;
  for (const auto& e : fs::directory_iterator(root)) {
    if (fs::exists(e.path() / "state.json")) return true;
  }
  return false;
}

// done.json of a finished run with this fingerprint; ConfigError for another fingerprint.
std::optional<json> finished_marker(const RunPlan& r) {
  const std::string path = r.dir + "/done.json";
  if (!fs::exists(path)) return std::nullopt;
  json j = read_json_file(path);
  if (j.value("fingerprint", "") != r.fingerprint) {
    throw ConfigError(fmt::format(
        "{}: this run was finished with another configuration (fingerprint {}, the sweep now gives {}); "
        "delete {} to redo it, or give the sweep another --out",
        path, j.value("fingerprint", "?"), r.fingerprint, r.dir));
  }
  return j;
}

SweepSeedResult result_from_marker(const json& j) {
  SweepSeedResult s;
  s.seed = j.at("seed").get<uint64_t>();
  s.result.val = scores_from_json(j.at("val"));
  s.result.test = scores_from_json(j.at("test"));
  s.val_n = j.value("val_pairs", 0);
  s.test_n = j.value("test_pairs", 0);
  return s;
}

// Trains (or resumes, or only evaluates) one run and writes its done.json; returns the status.
SweepRunStatus execute_run(const SweepConfig& c, const RunPlan& r) {
  SweepRunStatus status = SweepRunStatus::kTrained;
  const std::string trained_marker = r.dir + "/trained.json";
  const bool trained = fs::exists(trained_marker) &&
                       read_json_file(trained_marker).value("fingerprint", "") == r.fingerprint;
  const auto t0 = Clock::now();
  json train_info;
  if (trained) {
    status = SweepRunStatus::kEvaluated;
    log_info("sweep: {} seed {}: trained earlier, evaluating", r.cell->name, r.seed);
    train_info = read_json_file(trained_marker);
  } else {
    const std::string config_path = r.dir + "/config.yaml";
    const bool same_config = fs::exists(config_path) && read_text_file(config_path) == train::to_yaml(train::with_absolute_paths(r.config));
    train::TrainResult result;
    if (same_config && has_checkpoint(r.dir)) {
      status = SweepRunStatus::kResumed;
      log_info("sweep: {} seed {}: unfinished run with a checkpoint, resuming {}", r.cell->name, r.seed, r.dir);
      result = train::resume_training(r.dir, eval::shard_evaluator());
    } else {
      if (fs::exists(r.dir)) {
        log_warn("sweep: {} seed {}: unfinished run in {} ({}); starting it again", r.cell->name, r.seed, r.dir,
                 same_config ? "no checkpoint" : "another config");
        check_output_folder({r.dir, OutputKind::kRun, {}, false, "sweep cell"});  // only a run motif wrote
        fs::remove_all(r.dir);
      }
      result = train::run_training(r.config, eval::shard_evaluator());
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    train_info = {{"fingerprint", r.fingerprint}, {"steps", result.steps}, {"final_loss", result.final_loss},
                  {"train_seconds", seconds}};
    write_text_atomically(trained_marker, train_info.dump(2) + "\n");
  }

  const auto t_eval = Clock::now();
  json done = {{"fingerprint", r.fingerprint},
               {"cell", r.cell->name},
               {"seed", r.seed},
               {"representation", r.cell->representation},
               {"human_demos", r.cell->counts.human_train},
               {"robot_demos", r.cell->counts.robot_train},
               {"steps", train_info.value("steps", 0)},
               {"final_loss", train_info.value("final_loss", 0.0)},
               {"train_seconds", train_info.value("train_seconds", 0.0)},
               {"adapter", enum_name(c.eval.adapter, kAdapterChoices)},
               {"eval_shards", r.cell->eval_shards}};
  {
    train::Session session = train::open_run(r.dir, c.eval.adapter == AdapterChoice::kBest);
    for (const auto& [key, split] : {std::pair<std::string, std::string>{"val", c.eval.val_split},
                                     std::pair<std::string, std::string>{"test", c.eval.test_split}}) {
      eval::EvalRequest req;
      req.shards = r.cell->eval_shards;
      req.split = split;
      req.out_dir = r.dir + "/eval";
      req.batch_size = c.eval.batch_size;
      req.max_items = c.eval.max_items;
      const eval::MetricsTable table = eval::run_evaluation(session, req);
      done[key] = scores_to_json(table.overall.scores);
      done[key + "_pairs"] = table.overall.counts.n();
    }
  }
  done["eval_seconds"] = std::chrono::duration<double>(Clock::now() - t_eval).count();
  write_text_atomically(r.dir + "/done.json", done.dump(2) + "\n");  // last: the completion marker
  return status;
}

std::string plan_text(const SweepConfig& c, const std::string& sweep_dir, const std::vector<CellPlan>& cells,
                      const std::vector<RunPlan>& runs, const std::vector<std::string>& states, bool have_data) {
  std::string out = fmt::format("sweep {} ({}): {} cells x {} seeds = {} runs in {}\n", enum_name(c.kind, kSweepKinds), c.source_file,
                                cells.size(), c.seeds.size(), cells.size() * c.seeds.size(), sweep_dir);
  if (!have_data) out += "(the synthetic data is not generated yet: demo counts are known after the first run)\n";
  out += fmt::format("{:<22} {:>6} {:>6} {:>6}  {:<40} {}\n", "cell", "human", "robot", "other", "train shards",
                     "runs");
  size_t k = 0;
  for (const auto& cell : cells) {
    std::vector<std::string> run_states;
    for (size_t s = 0; s < c.seeds.size(); ++s, ++k) {
      run_states.push_back(fmt::format("seed-{}: {}", runs[k].seed, states[k]));
    }
    const auto count = [&](int n) { return have_data ? std::to_string(n) : std::string("?"); };
    out += fmt::format("{:<22} {:>6} {:>6} {:>6}  {:<40} {}\n", cell.name, count(cell.counts.human_train),
                       count(cell.counts.robot_train), count(cell.counts.other),
                       fs::path(cell.train_shards).lexically_relative(sweep_dir).string(),
                       fmt::join(run_states, ", "));
  }
  return out;
}

}  // namespace

const char* to_string(SweepRunStatus status) {
  switch (status) {
    case SweepRunStatus::kSkipped: return "skipped (finished earlier)";
    case SweepRunStatus::kTrained: return "trained";
    case SweepRunStatus::kResumed: return "resumed";
    case SweepRunStatus::kEvaluated: return "evaluated";
    case SweepRunStatus::kPlanned: return "planned";
  }
  return "?";
}

SweepOutcome run_sweep(const SweepConfig& c, const SweepOptions& options) {
  const auto t0 = Clock::now();
  std::string sweep_dir = fs::path(c.out).lexically_normal().string();
  while (sweep_dir.size() > 1 && sweep_dir.back() == '/') sweep_dir.pop_back();
  // The base config must be valid before anything is built or trained.
  const train::TrainConfig base = base_train_config(c, sweep_dir + "/shards", "", std::nullopt);
  const std::string train_split = base.data.train_split;

  // Workers sharing the folder prepare the data and the full shards one at a time (the first does
  // the work, the others find it done).
  std::unique_ptr<FolderLock> preparing;
  if (!options.dry_run) preparing = wait_for_folder_lock(sweep_dir + "/locks/prepare", "motif sweep: preparing data");
  const auto data = load_data(c, sweep_dir, options.dry_run);
  if (data) check_splits(c, data->demos, train_split);
  const auto cells = plan_cells(c, sweep_dir, data ? &data->demos : nullptr, train_split);

  std::vector<RunPlan> runs;
  for (const auto& cell : cells) {
    for (const uint64_t seed : c.seeds) {
      RunPlan r;
      r.cell = &cell;
      r.seed = seed;
      r.dir = fmt::format("{}/cells/{}/seed-{}", sweep_dir, cell.folder, seed);
      r.config = base_train_config(c, cell.train_shards, r.dir, seed);
      r.fingerprint = run_fingerprint(c, cell, r.config);
      runs.push_back(std::move(r));
    }
  }
  std::vector<std::optional<json>> finished;
  std::vector<std::string> states;
  for (const auto& r : runs) {
    try {
      finished.push_back(data ? finished_marker(r) : std::nullopt);
    } catch (const ConfigError&) {
      if (!options.dry_run) throw;
      finished.push_back(std::nullopt);
      states.push_back("finished under another configuration (the sweep would stop here)");
      continue;
    }
    if (finished.back()) {
      states.push_back("done");
    } else if (fs::exists(r.dir + "/trained.json")) {
      states.push_back("evaluate");
    } else if (has_checkpoint(r.dir)) {
      states.push_back("resume or redo");
    } else {
      states.push_back("train");
    }
  }

  SweepOutcome outcome;
  outcome.plan = plan_text(c, sweep_dir, cells, runs, states, data.has_value());
  if (options.dry_run) {
    for (size_t i = 0; i < runs.size(); ++i) {
      outcome.runs.push_back({runs[i].cell->name, runs[i].seed, runs[i].dir,
                              finished[i] ? SweepRunStatus::kSkipped : SweepRunStatus::kPlanned, 0.0});
    }
    return outcome;
  }
  log_info("{}", outcome.plan);

  // Shards: the full build per representation, then each cell's own build.
  std::set<std::string> built;
  for (const auto& cell : cells) {
    if (built.insert(cell.eval_shards).second) {
      ensure_shards(cell.eval_shards, sweep_dir + "/data/manifest.json", data->demos, data->root, c.shards,
                    cell.representation);
    }
  }
  preparing.reset();

  size_t to_do = 0;
  for (const auto& f : finished) to_do += f ? 0 : 1;
  size_t executed = 0;
  double executed_seconds = 0.0;
  // Runs are claimed through lock folders on the shared sweep folder (SWEEP/locks/<cell>-seed-<s>,
  // common/folder_lock.h): any number of `motif sweep` processes on one --out, on one host or many
  // sharing the filesystem, take different runs; a run whose worker died is free again at once
  // (the kernel drops its lock) and the next worker resumes it from its checkpoint. Each worker
  // settles the runs in order, waits for the ones others hold, and stays until all are done so it
  // can take over a lost worker's run.
  std::vector<std::optional<json>> settled(runs.size());
  std::vector<SweepRunOutcome> run_outcomes(runs.size());
  size_t settled_count = 0;
  bool said_waiting = false;
  auto settle = [&](size_t i, SweepRunOutcome ro, json done) {
    run_outcomes[i] = std::move(ro);
    settled[i] = std::move(done);
    ++settled_count;
  };
  while (settled_count < runs.size()) {
    size_t held_elsewhere = 0;
    for (size_t i = 0; i < runs.size(); ++i) {
      if (settled[i]) continue;
      const RunPlan& r = runs[i];
      SweepRunOutcome ro{r.cell->name, r.seed, r.dir, SweepRunStatus::kSkipped, 0.0};
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const std::string eta = executed == 0 ? std::string("?")
                                            : format_duration(executed_seconds / static_cast<double>(executed) *
                                                              static_cast<double>(to_do - executed));
      if (finished[i]) {
        log_info("sweep: [{}/{}] {} seed {}: skipped, finished earlier ({}/done.json) | elapsed {} | ETA {}", i + 1,
                 runs.size(), r.cell->name, r.seed, r.dir, format_duration(elapsed), eta);
        settle(i, ro, *finished[i]);
        continue;
      }
      const auto claim = try_lock_folder(fmt::format("{}/locks/{}-seed-{}", sweep_dir, r.cell->folder, r.seed),
                                         "motif sweep: running this cell");
      if (claim == nullptr) {
        ++held_elsewhere;
        continue;
      }
      if (auto marker = finished_marker(r)) {  // finished by another worker meanwhile
        log_info("sweep: [{}/{}] {} seed {}: finished by another worker", i + 1, runs.size(), r.cell->name, r.seed);
        settle(i, ro, *marker);
        continue;
      }
      log_info("sweep: [{}/{}] {} seed {}: running ({} human + {} robot training demos) | elapsed {} | ETA {}",
               i + 1, runs.size(), r.cell->name, r.seed, r.cell->counts.human_train, r.cell->counts.robot_train,
               format_duration(elapsed), eta);
      if (!r.cell->trains_on_full) {
        // A cell's seeds share its shards: built once, under the cell's own lock.
        const auto building = wait_for_folder_lock(fmt::format("{}/locks/{}-shards", sweep_dir, r.cell->folder),
                                                   "motif sweep: building this cell's shards");
        ensure_shards(r.cell->train_shards, sweep_dir + "/cells/" + r.cell->folder + "/manifest.json",
                      r.cell->demos, data->root, c.shards, r.cell->representation);
      }
      const auto t_run = Clock::now();
      ro.status = execute_run(c, r);
      ro.seconds = std::chrono::duration<double>(Clock::now() - t_run).count();
      executed_seconds += ro.seconds;
      ++executed;
      log_info("sweep: [{}/{}] {} seed {}: {} in {}", i + 1, runs.size(), r.cell->name, r.seed, to_string(ro.status),
               format_duration(ro.seconds));
      settle(i, ro, read_json_file(r.dir + "/done.json"));
    }
    if (settled_count < runs.size()) {
      if (!said_waiting) {
        log_info("sweep: {} run(s) held by other workers; waiting to take over any whose worker stops", held_elsewhere);
      }
      said_waiting = true;
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }
  std::map<const CellPlan*, SweepCellResult> results;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunPlan& r = runs[i];
    outcome.runs.push_back(run_outcomes[i]);
    SweepCellResult& cr = results[r.cell];
    cr.name = r.cell->name;
    cr.folder = r.cell->folder;
    cr.human = r.cell->selection.human;
    cr.human_demos = r.cell->counts.human_train;
    cr.robot_demos = r.cell->counts.robot_train;
    cr.representation = r.cell->representation;
    cr.seeds.push_back(result_from_marker(*settled[i]));
  }
  for (const auto& cell : cells) outcome.cells.push_back(results.at(&cell));

  SweepDescription d;
  d.config_file = c.source_file;
  d.base_config = c.run.config + (c.run.overrides.empty() ? "" : " with run.overrides");
  d.data = data->description;
  d.shards = fmt::format("{}, {} negatives per demo (pool: {}), {} px",
                         c.kind == SweepKind::kCotrain ? c.shards.representation : std::string("per row"), c.shards.negatives,
                         enum_name(c.shards.negative_pool, data::kNegativePoolScopes), c.shards.image_size);
  d.eval = fmt::format("{} adapter, argmax (P(1) > 0.5), val split '{}', test split '{}'{}", enum_name(c.eval.adapter, kAdapterChoices),
                       c.eval.val_split, c.eval.test_split,
                       c.eval.max_items > 0 ? fmt::format(", first {} pairs", c.eval.max_items) : std::string());
  // The report from every run's done.json, written once: the workers finish together (each waits for
  // all runs), and under the report lock the first writes while the others find the marker naming
  // the same results.
  std::string results_key;
  for (const auto& done : settled) results_key += done->dump() + "\n";
  results_key = hex_hash(results_key + d.config_file + d.base_config + d.data + d.shards + d.eval);
  const auto reporting = wait_for_folder_lock(sweep_dir + "/locks/report", "motif sweep: writing the report");
  const std::string report_marker = sweep_dir + "/locks/report/written.json";
  const bool written = fs::exists(report_marker) && read_json_file(report_marker).value("results", "") == results_key &&
                       fs::exists(sweep_dir + (c.kind == SweepKind::kCotrain ? "/cotrain.md" : "/representations.md"));
  if (written) {
    outcome.reports = report_paths(c.kind == SweepKind::kCotrain, sweep_dir);
    log_info("sweep: the report of these results is already written (by another worker)");
  } else {
    outcome.reports = c.kind == SweepKind::kCotrain ? write_cotrain_report(outcome.cells, d, sweep_dir)
                                                    : write_representation_report(outcome.cells, d, sweep_dir);
    write_text_atomically(report_marker, json{{"results", results_key}}.dump(2) + "\n");
  }
  log_info("sweep: done in {} ({} runs run, {} skipped) -> {}",
           format_duration(std::chrono::duration<double>(Clock::now() - t0).count()), executed,
           runs.size() - executed, fmt::join(outcome.reports, ", "));
  return outcome;
}

}  // namespace motif::sweep
