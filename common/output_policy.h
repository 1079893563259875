// One rule for every command that writes: nothing is destroyed that the command did not create.
//
// A folder output carries a marker, DIR/.motif-output = {"kind": K, "files": [top-level entries]},
// written last, so a folder with a marker is complete and its listed entries were written by motif.
// An existing folder is replaced only when
//   - it is empty, or carries the marker of the same kind and holds nothing the marker does not list
//     (a user's extra file is never deleted), or --force was given; and never when it is
//   - "/", $HOME, the working directory or an ancestor of one of them, or
//   - an input of the same command or an ancestor of one (with or without --force).
// The new version is built in "DIR.tmp.<pid>" and swapped in with one atomic rename exchange
// (renameat2 RENAME_EXCHANGE; two renames where the filesystem lacks it), so the previous version
// stays complete until the new one is; it is removed afterwards. Leftovers of interrupted writes
// ("DIR.tmp.<pid>", "DIR.old.<pid>" of processes no longer running) are removed the next time that
// output is written; an "old" copy whose DIR vanished in the middle of a swap is put back first.
//
// Run folders are written in place (train appends checkpoints); their marker has no file list and
// the entries a run may hold are fixed (run_folder_entries()).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace motif {

enum class OutputKind {
  kCheckpoint,     // convert, merge: model.safetensors + config.json
  kAdapter,        // a PEFT adapter folder (RUN/adapter, RUN/best)
  kShards,         // build-shards: *.h5 + index.json (cache-features rewrites the *.h5 in place)
  kSynthData,      // synth: manifest.json, synth.json, demos/ (or the MotIF-1K layout)
  kRun,            // train: a run folder
  kRunCheckpoint,  // RUN/checkpoints/step-NNNNNNN
};

inline constexpr const char* kOutputMarker = ".motif-output";

const char* output_kind_name(OutputKind kind);

struct OutputTarget {
  std::string path;
  OutputKind kind = OutputKind::kCheckpoint;
  std::vector<std::string> inputs;  // what the command reads: never replaced, nor their ancestors
  bool force = false;               // replace a folder without this kind's marker (guards still hold)
  std::string option = "--out";     // named in messages
};

// The kind a folder's marker names; nullopt when it has none (or it cannot be read).
std::optional<OutputKind> output_marker_kind(const std::string& dir);

// Throws ConfigError, naming the folder and what to do, when target.path exists and may not be
// replaced (see above). Call before any expensive work.
void check_output_folder(const OutputTarget& target);

// A file output: never a directory, never an input of the command. An existing file is replaced
// atomically (write_atomically), as `cp` or `-o` would.
void check_output_file(const std::string& path, const std::vector<std::string>& inputs,
                       const std::string& option = "--out");

// check_output_folder, remove leftovers, fill(tmp) into a fresh "DIR.tmp.<pid>", write the marker
// listing what fill wrote, swap it in. On throw the temporary folder is removed and DIR is untouched.
void write_output_folder(const OutputTarget& target, const std::function<void(const std::string&)>& fill);

// Adds `entry` (a top-level name in dir) to dir's marker file list: for a file written into an
// output folder after its swap (train's best/trainable.safetensors beside the best adapter).
void add_to_output_marker(const std::string& dir, const std::string& entry);

// Marks a folder written in place (a run folder) with `kind` and no file list.
void mark_output_folder(const std::string& dir, OutputKind kind);

// The entries a run folder may hold; anything else in it is the user's.
const std::vector<std::string>& run_folder_entries();

// Removes "<path>.tmp.<pid>" / "<path>.old.<pid>" siblings left by processes no longer running
// (restoring an "old" copy when <path> itself is missing); returns how many were handled.
int remove_write_leftovers(const std::string& path);

// The same for every leftover directly inside `folder` (a run folder on resume).
int remove_write_leftovers_in(const std::string& folder);

// True when `inner` is `outer` or lies inside it (both made absolute and normalised; symlinks in
// existing parts resolved).
bool path_is_within(const std::string& inner, const std::string& outer);

}  // namespace motif
