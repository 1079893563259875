#include "common/staged_files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "common/error.h"
#include "common/fault_points.h"
#include "common/output_policy.h"

namespace motif {
namespace fs = std::filesystem;

StagedFiles::StagedFiles(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the folder ({})", dir_, ec.message()));
  // Only staging folders of dead writers: dir may be any folder of the user's (`eval --out .`).
  remove_write_leftovers((fs::path(dir_) / ".staged").string());
  staging_ = (fs::path(dir_) / fmt::format(".staged.tmp.{}", ::getpid())).string();
  fs::remove_all(staging_, ec);
  fs::create_directory(staging_, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the staging folder ({})", staging_, ec.message()));
}

StagedFiles::~StagedFiles() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

std::string StagedFiles::path(const std::string& name) const {
  MOTIF_CHECK(!name.empty() && name.find('/') == std::string::npos && name != "." && name != "..",
              "staged file name '{}' is not a bare file name", name);
  return (fs::path(staging_) / name).string();
}

void StagedFiles::commit() {
  MOTIF_CHECK(!committed_, "{}: staged files committed twice", dir_);
  // Two writers of one folder commit one after the other (an exclusive flock on the folder itself,
  // which leaves no file behind), so the folder ends with one writer's whole set.
  const int dir_fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0 || ::flock(dir_fd, LOCK_EX) != 0) {
    const std::string why = std::strerror(errno);
    if (dir_fd >= 0) ::close(dir_fd);
    throw Error(fmt::format("{}: cannot lock the folder to move the new files in ({})", dir_, why));
  }
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }  // closing drops the lock
  } unlock{dir_fd};
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(staging_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  for (const auto& name : names) {
    const fs::path from = fs::path(staging_) / name;
    std::error_code ec;
    fault_point("staged files, between two renames");
    fs::rename(from, fs::path(dir_) / name, ec);
    if (ec) {
      throw Error(fmt::format("{}: cannot move {} into place ({})", dir_, from.string(), ec.message()));
    }
  }
  committed_ = true;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

}  // namespace motif
