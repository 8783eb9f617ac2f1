#include "data/record_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace lidarpr::data {

std::size_t checked_record_count(const std::filesystem::path& path, std::size_t file_size,
                                 std::size_t record_size, std::string_view format) {
  if (file_size == 0) fail("scan file {} is empty (0 bytes, no points)", path.string());
  if (file_size % record_size != 0) {
    fail(
        "scan file {} is truncated or not a {} file: its size {} bytes is not a multiple of "
        "the {}-byte record ({} whole records, {} bytes left over)",
        path.string(), format, file_size, record_size, file_size / record_size,
        file_size % record_size);
  }
  return file_size / record_size;
}

namespace detail {

std::size_t open_record_file(const std::filesystem::path& path, std::size_t record_size,
                             std::string_view format, int& fd) {
  fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail("cannot open scan file {}: {}", path.string(), std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    fail("scan file {} is not a regular file", path.string());
  }
  try {
    return checked_record_count(path, static_cast<std::size_t>(info.st_size), record_size, format);
  } catch (...) {
    ::close(fd);
    throw;
  }
}

void read_all_and_close(const std::filesystem::path& path, int fd, void* data, std::size_t size) {
  auto* out = static_cast<unsigned char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t got = ::read(fd, out + done, size - done);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      const int error = errno;
      ::close(fd);
      if (got == 0) {
        fail("scan file {} shrank while being read ({} of {} bytes)", path.string(), done, size);
      }
      fail("cannot read scan file {}: {}", path.string(), std::strerror(error));
    }
    done += static_cast<std::size_t>(got);
  }
  ::close(fd);
}

}  // namespace detail

std::size_t read_record_file(const std::filesystem::path& path, std::size_t record_size,
                             std::string_view format, std::vector<unsigned char>& buffer) {
  int fd = -1;
  const std::size_t count = detail::open_record_file(path, record_size, format, fd);
  buffer.resize(count * record_size);
  detail::read_all_and_close(path, fd, buffer.data(), buffer.size());
  return count;
}

}  // namespace lidarpr::data
