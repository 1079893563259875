#include "common/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>

#include "common/error.h"
#include "common/log.h"

namespace motif {
namespace {

std::string read_all(int fd) {
  std::string text;
  char buf[256];
  ::lseek(fd, 0, SEEK_SET);
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0 && text.size() < 4096;) text.append(buf, static_cast<size_t>(n));
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

}  // namespace

FolderLock::FolderLock(const std::string& dir, const std::string& purpose) {
  const std::string path = dir + "/" + kFolderLockFile;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(fmt::format("{}: cannot open the folder's lock file: {}", path, std::strerror(errno)));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const auto holder = read_all(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw ConfigError(fmt::format("{}: in use by another process ({}); wait for it to finish or choose another folder",
                                    dir, holder.empty() ? "unknown" : holder));
    }
    throw Error(fmt::format("{}: cannot lock: {}", path, std::strerror(err)));
  }
  const auto previous = read_all(fd_);
  if (!previous.empty()) {
    log_warn("{}: taking over the lock left by a process that no longer runs ({})", dir, previous);
  }
  const auto record = fmt::format("pid {} ({})\n", ::getpid(), purpose);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, record.data(), record.size(), 0) != static_cast<ssize_t>(record.size())) {
    // The lock holds without the record; only the message of a competing process is poorer.
    log_warn("{}: cannot record the lock holder: {}", path, std::strerror(errno));
  }
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  if (::ftruncate(fd_, 0) != 0) {
    // An unreleased record only makes the next holder print a takeover message.
  }
  ::close(fd_);  // releases the flock
}

std::unique_ptr<FolderLock> try_lock_folder(const std::string& dir, const std::string& purpose) {
  std::filesystem::create_directories(dir);
  try {
    return std::make_unique<FolderLock>(dir, purpose);
  } catch (const ConfigError&) {
    return nullptr;  // held by another process
  }
}

std::unique_ptr<FolderLock> wait_for_folder_lock(const std::string& dir, const std::string& purpose,
                                                 std::chrono::milliseconds poll) {
  std::filesystem::create_directories(dir);
  bool said = false;
  for (;;) {
    try {
      return std::make_unique<FolderLock>(dir, purpose);
    } catch (const ConfigError& e) {
      if (!said) log_info("waiting: {}", e.what());
      said = true;
    }
    std::this_thread::sleep_for(poll);
  }
}

}  // namespace motif
