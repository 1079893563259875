#include "common/output_policy.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/fault_points.h"
#include "common/folder_lock.h"
#include "common/log.h"

namespace motif {
namespace fs = std::filesystem;
namespace {

// Absolute, normalised, without a trailing slash ("out/" and "out" name one folder).
fs::path normalised(const std::string& path) {
  auto p = fs::absolute(path).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

// As normalised(), with symlinks in the existing part resolved.
fs::path resolved(const std::string& path) {
  std::error_code ec;
  auto p = fs::weakly_canonical(normalised(path), ec);
  return ec ? normalised(path) : p;
}

bool is_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

bool process_running(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

nlohmann::json read_marker(const fs::path& dir) {
  const auto file = dir / kOutputMarker;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return nullptr;
  try {
    return nlohmann::json::parse(read_text_file(file.string()));
  } catch (const std::exception&) {
    return nullptr;
  }
}

// The kind a marker names; nullopt for a missing or malformed marker.
std::optional<OutputKind> kind_of(const nlohmann::json& marker) {
  if (!marker.is_object() || !marker.contains("kind") || !marker["kind"].is_string()) return std::nullopt;
  const auto name = marker["kind"].get<std::string>();
  for (auto k : {OutputKind::kCheckpoint, OutputKind::kAdapter, OutputKind::kShards, OutputKind::kSynthData,
                 OutputKind::kRun, OutputKind::kRunCheckpoint}) {
    if (name == output_kind_name(k)) return k;
  }
  return std::nullopt;
}

// Top-level entries of `dir` that its marker does not account for (the user's files).
std::vector<std::string> unlisted_entries(const fs::path& dir, const nlohmann::json& marker, OutputKind kind) {
  std::set<std::string> listed{kOutputMarker};
  if (kind == OutputKind::kRun) {
    listed.insert(run_folder_entries().begin(), run_folder_entries().end());
  } else if (marker.is_object() && marker.contains("files") && marker["files"].is_array()) {
    for (const auto& f : marker["files"]) {
      if (f.is_string()) listed.insert(f.get<std::string>());
    }
  }
  std::vector<std::string> extra;
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto name = e.path().filename().string();
    if (!listed.count(name)) extra.push_back(name);
  }
  std::sort(extra.begin(), extra.end());
  return extra;
}

std::string listing(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < 5; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > 5) s += fmt::format(", … ({} in all)", names.size());
  return s;
}

void write_marker(const fs::path& dir, OutputKind kind, const nlohmann::json& files) {
  nlohmann::json marker{{"kind", output_kind_name(kind)}, {"written_by", "motif"}};
  if (!files.is_null()) marker["files"] = files;
  write_text_atomically((dir / kOutputMarker).string(), marker.dump(1) + "\n");
}

// Puts `tmp` in place of `dir`: one atomic exchange when dir exists (then the old version, now at
// tmp, is removed), a no-replace rename when it does not.
void swap_in(const fs::path& tmp, const fs::path& dir) {
  if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, dir.c_str(), RENAME_NOREPLACE) == 0) return;
  int err = errno;
  if (err == EEXIST || err == ENOTEMPTY) {
    if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
      fault_point("versions exchanged, before the old one is removed");
      std::error_code ignored;
      fs::remove_all(tmp, ignored);
      return;
    }
    err = errno;
  }
  if (err != EINVAL && err != ENOSYS) {
    throw Error(fmt::format("{}: cannot put the new version in place: {}", dir.string(), std::strerror(err)));
  }
  // A filesystem without renameat2 flags: two renames; a kill between them leaves DIR.old.<pid>,
  // which remove_write_leftovers() puts back.
  const fs::path old = dir.string() + fmt::format(".old.{}", ::getpid());
  const bool had_old = fs::exists(fs::symlink_status(dir));
  if (had_old) fs::rename(dir, old);
  fault_point("old version moved away, before the new one moves in");
  fs::rename(tmp, dir);
  if (had_old) fs::remove_all(old);
}

}  // namespace

const char* output_kind_name(OutputKind kind) {
  switch (kind) {
    case OutputKind::kCheckpoint: return "checkpoint";
    case OutputKind::kAdapter: return "adapter";
    case OutputKind::kShards: return "shards";
    case OutputKind::kSynthData: return "synth-data";
    case OutputKind::kRun: return "run";
    case OutputKind::kRunCheckpoint: return "run-checkpoint";
  }
  return "?";
}

const std::vector<std::string>& run_folder_entries() {
  static const std::vector<std::string> entries{
      "config.yaml", "metrics.jsonl", "checkpoints", "adapter", "best", "trainable.safetensors",
      "eval",        kFolderLockFile, "trained.json", "done.json"};
  return entries;
}

std::optional<OutputKind> output_marker_kind(const std::string& dir) { return kind_of(read_marker(normalised(dir))); }

bool path_is_within(const std::string& inner, const std::string& outer) {
  return is_within(resolved(inner), resolved(outer));
}

void check_output_folder(const OutputTarget& t) {
  const fs::path dir = normalised(t.path);
  const std::string kind = output_kind_name(t.kind);
  const auto status = fs::symlink_status(dir);
  if (!fs::exists(status)) return;
  if (fs::is_symlink(status)) {
    throw ConfigError(fmt::format("{} {}: is a symbolic link; name the folder it points to ({}) instead", t.option,
                                  dir.string(), fs::read_symlink(dir).string()));
  }
  if (!fs::is_directory(status)) {
    throw ConfigError(fmt::format("{} {}: exists and is not a folder (a {} folder is written there); choose another "
                                  "{}", t.option, dir.string(), kind, t.option));
  }
  const fs::path real = resolved(t.path);
  const auto refuse = [&](const std::string& what) {
    throw ConfigError(fmt::format("{} {}: refusing to replace {}; choose another {}", t.option, dir.string(), what,
                                  t.option));
  };
  if (real == real.root_path()) refuse("the root folder");
  if (const char* home = std::getenv("HOME"); home && *home) {
    const auto real_home = resolved(home);
    if (is_within(real_home, real)) refuse(real == real_home ? "your home folder" : "an ancestor of your home folder");
  }
  const auto cwd = resolved(fs::current_path().string());
  if (is_within(cwd, real)) refuse(real == cwd ? "the working directory" : "an ancestor of the working directory");
  for (const auto& input : t.inputs) {
    if (input.empty()) continue;
    const auto in = resolved(input);
    if (is_within(in, real)) refuse(in == real ? "an input of this command" : fmt::format("a folder holding the input {}", input));
  }
  if (fs::is_empty(dir)) return;
  const auto marker = read_marker(dir);
  const auto found = kind_of(marker);
  if (t.force) {
    log_warn("{} {}: replacing it (--force){}", t.option, dir.string(),
             found == t.kind ? "" : ", although it holds no motif " + kind + " marker");
    return;
  }
  if (!found) {
    throw ConfigError(fmt::format("{} {}: exists and was not written by motif as a {} folder (no {} marker); "
                                  "choose another {}, empty it, or pass --force to replace it",
                                  t.option, dir.string(), kind, kOutputMarker, t.option));
  }
  if (*found != t.kind) {
    throw ConfigError(fmt::format("{} {}: holds motif's {} output, not a {}; choose another {} (or --force to "
                                  "replace it)", t.option, dir.string(), output_kind_name(*found), kind, t.option));
  }
  const auto extra = unlisted_entries(dir, marker, t.kind);
  if (!extra.empty()) {
    throw ConfigError(fmt::format("{} {}: holds files motif did not write there ({}); move them away or pass --force "
                                  "to replace the folder with them", t.option, dir.string(), listing(extra)));
  }
}

void check_output_file(const std::string& path, const std::vector<std::string>& inputs, const std::string& option) {
  const fs::path file = normalised(path);
  if (fs::is_directory(file)) {
    throw ConfigError(fmt::format("{} {}: is a folder; name a file", option, file.string()));
  }
  for (const auto& input : inputs) {
    if (!input.empty() && resolved(input) == resolved(path)) {
      throw ConfigError(fmt::format("{} {}: is an input of this command; choose another {}", option, file.string(), option));
    }
  }
}

namespace {

// "<base>.tmp.<pid>" / "<base>.old.<pid>" of a process that no longer runs (or of this one, whose
// write is over): {base, is_old}; nullopt for any other name.
std::optional<std::pair<std::string, bool>> leftover_of(const std::string& entry) {
  for (const std::string tag : {".tmp.", ".old."}) {
    const auto at = entry.rfind(tag);
    if (at == std::string::npos || at == 0) continue;
    const auto digits = entry.substr(at + tag.size());
    if (digits.empty() || digits.size() > 7 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid != ::getpid() && process_running(pid)) return std::nullopt;  // another writer is at work
    return std::make_pair(entry.substr(0, at), tag == ".old.");
  }
  return std::nullopt;
}

// Handles the leftovers in `folder` whose base name passes `wanted`.
int handle_leftovers(const fs::path& folder, const std::function<bool(const std::string&)>& wanted) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return 0;
  std::vector<std::pair<fs::path, std::pair<std::string, bool>>> found;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const auto what = leftover_of(e.path().filename().string());
    if (what && wanted(what->first)) found.emplace_back(e.path(), *what);
  }
  int handled = 0;
  for (const auto& [leftover, what] : found) {
    const fs::path target = folder / what.first;
    if (what.second && !fs::exists(fs::symlink_status(target))) {
      fs::rename(leftover, target, ec);
      if (!ec) {
        log_warn("{}: put back the previous version from {} (a write was interrupted mid-swap)", target.string(),
                 leftover.string());
        ++handled;
        continue;
      }
    }
    fs::remove_all(leftover, ec);
    if (ec) {
      log_warn("{}: cannot remove the leftover of an interrupted write ({}); remove it with: rm -rf '{}'",
               leftover.string(), ec.message(), leftover.string());
      continue;
    }
    log_info("{}: removed the leftover of an interrupted write", leftover.string());
    ++handled;
  }
  return handled;
}

}  // namespace

int remove_write_leftovers(const std::string& path) {
  const fs::path target = normalised(path);
  const std::string name = target.filename().string();
  return handle_leftovers(target.parent_path(), [&](const std::string& base) { return base == name; });
}

int remove_write_leftovers_in(const std::string& folder) {
  return handle_leftovers(normalised(folder), [](const std::string&) { return true; });
}

void write_output_folder(const OutputTarget& t, const std::function<void(const std::string&)>& fill) {
  check_output_folder(t);
  const fs::path dir = normalised(t.path);
  remove_write_leftovers(dir.string());
  const fs::path tmp = dir.string() + fmt::format(".tmp.{}", ::getpid());
  std::error_code ignored;
  fs::remove_all(tmp, ignored);
  fs::create_directories(tmp);
  try {
    fill(tmp.string());
    fault_point("folder filled, before its marker");
    nlohmann::json files = nlohmann::json::array();
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(tmp)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    for (const auto& n : names) files.push_back(n);
    write_marker(tmp, t.kind, files);  // last: a folder with its marker is complete
    check_output_folder(t);            // another writer may have put something there meanwhile
    fault_point("folder complete, before the swap");
    swap_in(tmp, dir);
    fault_point("folder swapped in");
  } catch (...) {
    fs::remove_all(tmp, ignored);
    throw;
  }
}

void add_to_output_marker(const std::string& dir, const std::string& entry) {
  auto marker = read_marker(normalised(dir));
  if (!marker.is_object() || !marker.contains("files") || !marker["files"].is_array()) return;
  for (const auto& f : marker["files"]) {
    if (f == entry) return;
  }
  marker["files"].push_back(entry);
  write_text_atomically((normalised(dir) / kOutputMarker).string(), marker.dump(1) + "\n");
}

void mark_output_folder(const std::string& dir, OutputKind kind) {
  write_marker(normalised(dir), kind, nullptr);
}

}  // namespace motif
