// Where motif finds the files it ships (configs, presets, the demo tokenizer, the SentencePiece
// shim), for a binary in the build tree and for an installed one (`cmake --install build --prefix
// P`: P/bin/motif, P/lib/motif/libmotif_spm_shim.so, P/share/motif/configs/...).
#pragma once

#include <filesystem>
#include <string>

namespace motif {

// The running executable's folder (/proc/self/exe).
std::filesystem::path executable_dir();

// P/share/motif when the executable runs from P/bin with the shipped files installed beside it;
// otherwise the source tree it was built from.
std::filesystem::path shipped_root();

// `path` when it exists as given (absolute, or relative to the working directory); otherwise a
// relative path that exists under shipped_root() (configs/tiny.yaml -> P/share/motif/configs/tiny.yaml);
// otherwise `path` unchanged, for the caller's error to name.
std::string resolve_shipped(const std::string& path);

}  // namespace motif
