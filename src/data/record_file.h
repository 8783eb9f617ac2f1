#pragma once
/// \file
/// Reading fixed-size binary record files (KITTI, NCLT, HeLiPR scans) in one read(2), with
/// the size checks every format needs: a size that is not a multiple of the record size is
/// corrupt, and the message names the file, its size and the record size.

#include <cstddef>
#include <filesystem>
#include <string_view>
#include <vector>

namespace lidarpr::data {

/// Number of `record_size`-byte records in `file_size` bytes; throws lidarpr::Error naming
/// `path`, the size and the record size when the file is empty or not a whole number of
/// records. `format` names the record layout in the message (e.g. "KITTI 4 x float32").
std::size_t checked_record_count(const std::filesystem::path& path, std::size_t file_size,
                                 std::size_t record_size, std::string_view format);

/// Reads a whole file of `record_size`-byte records into `buffer` (resized to fit, reused
/// across calls); returns the record count. Thread-safe (no shared state).
std::size_t read_record_file(const std::filesystem::path& path, std::size_t record_size,
                             std::string_view format, std::vector<unsigned char>& buffer);

/// Reads a whole record file straight into `out` (resized to the record count), when
/// T is exactly one record (sizeof(T) == record size), saving a copy.
template <typename T>
std::size_t read_record_file_into(const std::filesystem::path& path, std::string_view format,
                                  std::vector<T>& out);

namespace detail {
/// Opens `path`, checks its size, returns {fd, record count}; the caller reads and closes.
std::size_t open_record_file(const std::filesystem::path& path, std::size_t record_size,
                             std::string_view format, int& fd);
/// Reads exactly `size` bytes from `fd` into `data` and closes it; throws naming `path`.
void read_all_and_close(const std::filesystem::path& path, int fd, void* data, std::size_t size);
}  // namespace detail

template <typename T>
std::size_t read_record_file_into(const std::filesystem::path& path, std::string_view format,
                                  std::vector<T>& out) {
  int fd = -1;
  const std::size_t count = detail::open_record_file(path, sizeof(T), format, fd);
  out.resize(count);
  detail::read_all_and_close(path, fd, out.data(), count * sizeof(T));
  return count;
}

}  // namespace lidarpr::data
