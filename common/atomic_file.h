// Outputs are never half-written: write to "<path>.tmp.<pid>", fsync, then rename over <path>.
#pragma once

#include <functional>
#include <string>

namespace motif {

// Calls write(tmp_path) and renames tmp_path to path when it returns; removes tmp_path on throw.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Convenience: atomically replace a text file.
void write_text_atomically(const std::string& path, const std::string& text);

// Reads a whole file; throws motif::Error naming the file when it cannot.
std::string read_text_file(const std::string& path);

// Replace directory `dir` by `tmp_dir` (which must exist): rename old away, rename new in, remove old.
void replace_directory(const std::string& tmp_dir, const std::string& dir);

// Creates an empty "<dir>.tmp.<pid>", calls fill(tmp) and swaps it in for `dir`; on throw the
// temporary folder is removed and `dir` is left as it was.
void write_directory_atomically(const std::string& dir, const std::function<void(const std::string&)>& fill);

}  // namespace motif
