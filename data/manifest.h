// Raw demonstrations as they come: one Demo per recorded episode, loaded from a manifest.
//
// Manifest schema (JSON list, or JSONL with one object per line), paths relative to --root:
//   {"id": "human-0007", "agent": "human"|"robot", "category": "shake",
//    "task": "shake the bottle", "motion": "move up and down 3 times", "split": "train",
//    "video": "demos/human-0007/frames" (frame folder of PNG/JPG, or a video file),
//    "last_frame": "demos/human-0007/last.png",
//    "trajectory": [[x, y], ...]            (point of interest, image pixels, one per step)
//    "num_steps": 24, "meta": {...}}         (optional)
// MotIF-1K's own annotation files are read by motif1k_manifest.h.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace motif::data {

struct Point2 {
  float x = 0.f;
  float y = 0.f;
};

struct Demo {
  std::string id;
  std::string agent;     // "human" | "robot"
  std::string category;  // task category, e.g. "shake"
  std::string task;      // task instruction
  std::string motion;    // motion description
  std::string split;     // "train" | "val" | "test" | anything the user chose
  std::string video;     // absolute path (frame folder or video file); may be empty
  std::string last_frame;  // absolute path; may be empty (then taken from the video)
  std::vector<Point2> trajectory;
  std::string source;    // "<manifest file>:<entry index>" for messages
};

// Longest task instruction or motion description accepted (bytes); MotIF's are under 150. A longer
// one is an input error, not a prompt that would exhaust memory at training time.
inline constexpr size_t kMaxTextBytes = 4096;

// Accepted values of Demo::agent.
bool is_valid_agent(const std::string& agent);

// Resolves `rel` under `root` (lexically normalised); a path escaping the root is a DataError
// naming `what` (e.g. "m.json:3: video"). Absolute paths must also lie under the root, and so must
// the file a symbolic link on the way leads to, unless symlinks are followed (--follow-symlinks).
std::string resolve_under_root(const std::string& root, const std::string& rel,
                               const std::string& what);

// --follow-symlinks: data paths may lead outside their root through symbolic links. A choice of
// the whole command, set once by the command line before any data is read.
void set_follow_symlinks(bool follow);
bool follow_symlinks();

// Loads a manifest in the schema above (format detected from the first non-space character:
// '[' JSON list, '{' JSONL). Errors (bad JSON, missing or mistyped keys, bad agent, escaping
// paths) are DataErrors naming file, entry and key.
std::vector<Demo> load_manifest(const std::string& path, const std::string& root);

// Writes demos (paths made relative to root) as a JSON list, atomically.
void write_manifest(const std::string& path, const std::string& root,
                    const std::vector<Demo>& demos);

// Options used for MotIF-1K annotation files and for defaults of our own schema.
struct ManifestDefaults {
  std::optional<std::string> agent;     // overrides inference from the file name
  std::optional<std::string> category;  // overrides inference from the task instruction
  std::string split = "train";          // used when an entry has none
};

// Detects the format (our schema or MotIF-1K's *_motion_data_info.json) and loads it.
std::vector<Demo> load_any_manifest(const std::string& path, const std::string& root,
                                    const ManifestDefaults& defaults);

// Throws a DataError when two demos share an id (naming both sources).
void check_unique_ids(const std::vector<Demo>& demos);

}  // namespace motif::data

namespace motif::data {
// MotIF-1K task instruction -> one of the 13 category names ("unknown" when no keyword matches).
std::string category_from_instruction(const std::string& instruction);
}  // namespace motif::data
