#include "data/manifest.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/output_policy.h"
#include "data/manifest_json.h"

namespace motif::data {
namespace fs = std::filesystem;
using nlohmann::json;

bool is_valid_agent(const std::string& agent) { return agent == "human" || agent == "robot"; }

std::string resolve_under_root(const std::string& root, const std::string& rel,
                               const std::string& what) {
  const fs::path base = fs::absolute(root).lexically_normal();
  fs::path p = fs::path(rel);
  if (p.is_relative()) p = base / p;
  p = p.lexically_normal();
  // Escapes when the normalised path is not base or below it.
  const fs::path r = p.lexically_relative(base);
  if (r.empty() || *r.begin() == "..") {
    throw DataError(fmt::format("{}: path '{}' escapes the root folder '{}'", what, rel,
                                base.string()));
  }
  if (!follow_symlinks() && !path_is_within(p.string(), base.string())) {
    std::error_code ec;
    throw DataError(fmt::format("{}: path '{}' leads outside the root folder '{}' through a symbolic link (to {}); "
                                "pass --follow-symlinks to allow it", what, rel, base.string(),
                                fs::weakly_canonical(p, ec).string()));
  }
  return p.string();
}

namespace {
std::atomic<bool> g_follow_symlinks{false};
}  // namespace

void set_follow_symlinks(bool follow) { g_follow_symlinks = follow; }
bool follow_symlinks() { return g_follow_symlinks; }

namespace detail {

namespace {

// One JSONL line as a JSON value; DataError naming the file and line.
json parse_jsonl_line(const std::string& line, const std::string& path, int64_t line_no) {
  try {
    return json::parse(line);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers past double
    throw DataError(fmt::format("{}:{}: invalid JSONL line: {}", path, line_no, e.what()));
  }
}

bool blank(const std::string& line) { return line.find_first_not_of(" \t\r") == std::string::npos; }

}  // namespace

std::vector<json> parse_json_entries(const std::string& path) {
  const std::string text = read_text_file(path);
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) throw DataError(fmt::format("{}: empty manifest", path));
  std::vector<json> entries;
  if (text[first] == '[') {
    try {
      json all = json::parse(text);
      for (auto& e : all) entries.push_back(std::move(e));
    } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers past double
      throw DataError(fmt::format("{}: invalid JSON: {}", path, e.what()));
    }
  } else {
    size_t pos = 0;
    int64_t line_no = 0;
    while (pos < text.size()) {
      size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      ++line_no;
      const std::string line = text.substr(pos, end - pos);
      pos = end + 1;
      if (!blank(line)) entries.push_back(parse_jsonl_line(line, path, line_no));
    }
  }
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].is_object()) {
      throw DataError(fmt::format("{}: entry {}: expected a JSON object, got {}", path, i,
                                  entries[i].type_name()));
    }
  }
  return entries;
}

void for_each_jsonl_object(const std::string& path, const std::string& what,
                           const std::function<void(const json&, int64_t)>& fn) {
  std::ifstream in(path);
  if (!in) throw DataError(fmt::format("{}: cannot open the {}", path, what));
  std::string line;
  for (int64_t n = 1; std::getline(in, line); ++n) {
    if (blank(line)) continue;
    const json j = parse_jsonl_line(line, path, n);
    if (!j.is_object()) throw DataError(fmt::format("{}:{}: expected a JSON object, got {}", path, n, j.type_name()));
    fn(j, n);
  }
}

std::string get_string(const json& e, const std::string& key, const std::string& where,
                       const std::optional<std::string>& fallback) {
  auto it = e.find(key);
  if (it == e.end() || it->is_null()) {
    if (fallback) return *fallback;
    throw DataError(fmt::format("{}: missing required key '{}'", where, key));
  }
  if (it->is_number_integer()) return std::to_string(it->get<int64_t>());
  if (!it->is_string()) {
    throw DataError(fmt::format("{}: key '{}': expected a string, got {}", where, key,
                                it->type_name()));
  }
  return it->get<std::string>();
}

std::vector<Point2> parse_trajectory(const json& t, const std::string& where) {
  if (!t.is_array()) {
    throw DataError(fmt::format("{}: key 'trajectory': expected a list of [x, y], got {}", where,
                                t.type_name()));
  }
  std::vector<Point2> out;
  out.reserve(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const json& p = t[i];
    double x = 0, y = 0;
    if (p.is_array() && p.size() >= 2 && p[0].is_number() && p[1].is_number()) {
      x = p[0].get<double>();
      y = p[1].get<double>();
    } else if (p.is_object() && p.contains("x") && p.contains("y") && p["x"].is_number() &&
               p["y"].is_number()) {
      x = p["x"].get<double>();
      y = p["y"].get<double>();
    } else {
      throw DataError(fmt::format("{}: trajectory[{}]: expected [x, y] numbers, got {}", where, i,
                                  p.dump()));
    }
    if (!std::isfinite(x) || !std::isfinite(y)) {
      throw DataError(fmt::format("{}: trajectory[{}]: non-finite point", where, i));
    }
    out.push_back({static_cast<float>(x), static_cast<float>(y)});
  }
  return out;
}

void check_num_steps(const json& e, const Demo& d) {
  auto it = e.find("num_steps");
  if (it == e.end() || !it->is_number_integer()) return;
  const int64_t n = it->get<int64_t>();
  if (n != static_cast<int64_t>(d.trajectory.size())) {
    log_warn("demo {} ({}): num_steps {} differs from the trajectory length {}; using the "
             "trajectory as given", d.id, d.source, n, d.trajectory.size());
  }
}

}  // namespace detail

std::vector<Demo> load_manifest(const std::string& path, const std::string& root) {
  static const std::set<std::string> kKnown = {"id", "agent", "category", "task", "motion",
                                               "split", "video", "last_frame", "trajectory",
                                               "num_steps", "meta"};
  std::vector<Demo> demos;
  const auto entries = detail::parse_json_entries(path);
  std::set<std::string> unknown;
  for (size_t i = 0; i < entries.size(); ++i) {
    const json& e = entries[i];
    Demo d;
    d.source = fmt::format("{}: entry {}", path, i);
    d.id = detail::get_string(e, "id", d.source, std::nullopt);
    d.source = fmt::format("{}: entry {} (id {})", path, i, d.id);
    d.agent = detail::get_string(e, "agent", d.source, std::nullopt);
    if (!is_valid_agent(d.agent)) {
      throw DataError(fmt::format("{}: key 'agent': expected \"human\" or \"robot\", got \"{}\"",
                                  d.source, d.agent));
    }
    d.category = detail::get_string(e, "category", d.source, std::nullopt);
    d.task = detail::get_string(e, "task", d.source, std::nullopt);
    d.motion = detail::get_string(e, "motion", d.source, std::nullopt);
    d.split = detail::get_string(e, "split", d.source, std::string("train"));
    const std::string video = detail::get_string(e, "video", d.source, std::string());
    const std::string last = detail::get_string(e, "last_frame", d.source, std::string());
    if (video.empty() && last.empty()) {
      throw DataError(fmt::format("{}: needs 'video' or 'last_frame'", d.source));
    }
    if (!video.empty()) d.video = resolve_under_root(root, video, d.source + ": video");
    if (!last.empty()) d.last_frame = resolve_under_root(root, last, d.source + ": last_frame");
    auto t = e.find("trajectory");
    if (t == e.end()) throw DataError(fmt::format("{}: missing required key 'trajectory'", d.source));
    d.trajectory = detail::parse_trajectory(*t, d.source);
    detail::check_num_steps(e, d);
    for (auto it = e.begin(); it != e.end(); ++it) {
      if (!kKnown.count(it.key())) unknown.insert(it.key());
    }
    demos.push_back(std::move(d));
  }
  for (const auto& k : unknown) log_warn("{}: ignoring unknown key '{}' (use 'meta' for extras)", path, k);
  return demos;
}

void write_manifest(const std::string& path, const std::string& root,
                    const std::vector<Demo>& demos) {
  const fs::path base = fs::absolute(root).lexically_normal();
  auto rel = [&](const std::string& p) {
    return p.empty() ? std::string() : fs::path(p).lexically_relative(base).string();
  };
  json all = json::array();
  for (const auto& d : demos) {
    json traj = json::array();
    for (const auto& p : d.trajectory) traj.push_back({p.x, p.y});
    all.push_back({{"id", d.id}, {"agent", d.agent}, {"category", d.category}, {"task", d.task},
                   {"motion", d.motion}, {"split", d.split}, {"video", rel(d.video)},
                   {"last_frame", rel(d.last_frame)}, {"num_steps", d.trajectory.size()},
                   {"trajectory", traj}});
  }
  write_text_atomically(path, all.dump(1) + "\n");
}

void check_unique_ids(const std::vector<Demo>& demos) {
  std::map<std::string, const Demo*> seen;
  for (const auto& d : demos) {
    auto [it, inserted] = seen.emplace(d.id, &d);
    if (!inserted) {
      throw DataError(fmt::format("duplicate demo id '{}': {} and {}", d.id, it->second->source,
                                  d.source));
    }
  }
}

}  // namespace motif::data
