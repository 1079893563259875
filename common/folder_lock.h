// An exclusive lock on a folder for the life of the object: DIR/.motif-lock, held with flock(2),
// records the holder's pid and purpose. A second process gets a ConfigError naming the holder. The
// kernel drops the lock of a process that dies (kill -9), so a stale lock is free at once; the pid it
// left in the file is named when it is taken over.
#pragma once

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

}  // namespace motif
