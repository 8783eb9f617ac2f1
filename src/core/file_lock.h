#pragma once
/// \file
/// An advisory lock on a file (flock(2)), held for the lifetime of the object, so that two
/// processes working on the same output (two `cache build` of one config) take turns
/// instead of racing. The kernel releases it when the process ends, however it ends, so a
/// killed process never leaves a stale lock behind.

#include <filesystem>
#include <string>

namespace lidarpr {

class FileLock {
 public:
  /// Creates `path` if needed and locks it exclusively. When another process holds it, logs
  /// that this one waits for `what` and blocks until it is free.
  FileLock(std::filesystem::path path, const std::string& what);
  ~FileLock();

  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace lidarpr
