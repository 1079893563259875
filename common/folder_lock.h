// An exclusive lock on a folder for the life of the object: DIR/.motif-lock, held with flock(2),
// records the holder's pid and purpose. A second process gets a ConfigError naming the holder. The
// kernel drops the lock of a process that dies (kill -9), so a stale lock is free at once; the pid it
// left in the file is named when it is taken over.
#pragma once

#include <chrono>
#include <memory>
#include <string>

namespace motif {

inline constexpr const char* kFolderLockFile = ".motif-lock";

class FolderLock {
 public:
  // `dir` must exist. `purpose` goes into the file and other processes' errors ("motif train").
  FolderLock(const std::string& dir, const std::string& purpose);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// The lock of `dir` (created if absent) when no other process holds it, else nullptr.
std::unique_ptr<FolderLock> try_lock_folder(const std::string& dir, const std::string& purpose);

// The lock of `dir` (created if absent), waiting while another process holds it (polled; the
// holder is named in one log line).
std::unique_ptr<FolderLock> wait_for_folder_lock(const std::string& dir, const std::string& purpose,
                                                 std::chrono::milliseconds poll = std::chrono::milliseconds(500));

}  // namespace motif
