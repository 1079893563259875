// Helpers shared by all test binaries: fixture paths, temp dirs, tensor comparison with a report
// of the max abs diff and where it occurs (llm.c style), running the motif binary.
#pragma once

#include <ATen/core/Tensor.h>
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

namespace motif::test {

// tests/fixtures/<rel>; fails the test (throws) when the file is missing.
std::string fixture(const std::string& rel);

// A fresh empty directory under $TMPDIR, removed at process exit.
std::string temp_dir(const std::string& tag);

// The repository root (the fixtures live in tests/fixtures below it).
std::string repo_root();

// A whole file as bytes ("" when it cannot be read).
std::string read_file(const std::string& path);

// Path of the built motif binary.
std::string motif_binary();

// The CMake build directory the tests were built in (for `cmake --install`).
std::string build_dir();

// Runs a shell command, returns its exit code; stdout+stderr captured into *output if given.
int run_command(const std::string& command, std::string* output = nullptr);

// A loopback TCP port nothing listens on right now (bound to port 0, then released), for a
// data-parallel test's MASTER_PORT.
int free_port();

// A safetensors file's bytes: the 8-byte little-endian length, `header_json` padded with spaces
// to a multiple of 8, then `data_bytes` zero bytes (for files that lie about their contents).
std::string safetensors_bytes(const std::string& header_json, size_t data_bytes);

// Every regular file under `path` (or the file itself, as ""), relative name -> bytes; a
// folder's lock file is left out. Empty when `path` does not exist.
std::map<std::string, std::string> snapshot(const std::string& path);

// What interrupted writes left beside `path`: "<name>.tmp.<pid>", "<name>.old.<pid>".
std::vector<std::string> write_leftovers(const std::string& path);

struct Diff {
  double max_abs = 0.0;
  double max_rel = 0.0;
  int64_t where = -1;  // flat index of the max abs diff
};
Diff diff(const at::Tensor& actual, const at::Tensor& expected);

// gtest assertion: shapes equal and max |a - e| <= atol.
::testing::AssertionResult all_close(const std::string& name, const at::Tensor& actual,
                                     const at::Tensor& expected, double atol);
// gtest assertion: max |a - e| / max(|e|, tiny) <= rtol elementwise-by-tensor-norm.
::testing::AssertionResult rel_close(const std::string& name, const at::Tensor& actual,
                                     const at::Tensor& expected, double rtol);

}  // namespace motif::test
