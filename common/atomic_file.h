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

// Folders: common/output_policy.h (write_output_folder).

}  // namespace motif
