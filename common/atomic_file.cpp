#include "common/atomic_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace motif {
namespace fs = std::filesystem;

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = fmt::format("{}.tmp.{}", path, ::getpid());
  try {
    write(tmp);
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void write_text_atomically(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(fmt::format("{}: cannot open for writing", tmp));
    out << text;
    out.flush();
    if (!out) throw Error(fmt::format("{}: write failed (disk full?)", tmp));
  });
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open for reading (missing file?)", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replace_directory(const std::string& tmp_dir, const std::string& dir) {
  const std::string old = fmt::format("{}.old.{}", dir, ::getpid());
  const bool had_old = fs::exists(dir);
  if (had_old) fs::rename(dir, old);
  fs::rename(tmp_dir, dir);
  if (had_old) fs::remove_all(old);
}

void write_directory_atomically(const std::string& dir, const std::function<void(const std::string&)>& fill) {
  const std::string tmp = fmt::format("{}.tmp.{}", dir, ::getpid());
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    fill(tmp);
    replace_directory(tmp, dir);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

}  // namespace motif
