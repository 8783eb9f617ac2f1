#pragma once
/// \file
/// Crash-safe file replacement: data goes to a temporary file in the target's folder,
/// which is fsync'ed and renamed over the target only on commit(). A reader, or a
/// later run after a crash, sees either the old file or the complete new one.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace lidarpr {

class AtomicFileWriter {
 public:
  /// Creates the temporary file next to `target` (the folder must exist).
  explicit AtomicFileWriter(std::filesystem::path target);
  /// Without commit(), the temporary file is removed and the target left untouched.
  ~AtomicFileWriter();

  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }

  /// Flushes, fsyncs and renames the temporary file onto the target.
  void commit();

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }

 private:
  void flush_buffer();

  std::filesystem::path target_;
  std::filesystem::path temp_path_;
  int fd_ = -1;
  std::string buffer_;
  bool committed_ = false;
};

/// Replaces `target` with `content` atomically.
void atomic_write_file(const std::filesystem::path& target, std::string_view content);

/// Replaces `target` with whatever `produce` writes; if `produce` throws, the old file
/// stays as it was and the exception propagates.
void atomic_write_file(const std::filesystem::path& target,
                       const std::function<void(AtomicFileWriter&)>& produce);

/// Reads a whole file; throws lidarpr::Error naming the file when it cannot.
std::string read_file(const std::filesystem::path& path);

}  // namespace lidarpr
