#include "core/float_buffer.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "core/error.h"

namespace lidarpr {

FloatBuffer::FloatBuffer(std::size_t count, std::size_t memory_limit_bytes,
                         const std::filesystem::path& scratch_file)
    : count_(count) {
  const std::size_t bytes = count * sizeof(float);
  if (bytes <= memory_limit_bytes || count == 0) {
    heap_.assign(count, 0.0f);
    data_ = heap_.data();
    return;
  }
  const int fd = ::open(scratch_file.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0600);
  if (fd < 0)
    fail("cannot create the scratch file {}: {}", scratch_file.string(), std::strerror(errno));
  // ftruncate makes a sparse, zero-filled file: pages take disk space as they are written.
  if (::ftruncate(fd, static_cast<off_t>(bytes)) != 0) {
    const int error = errno;
    ::close(fd);
    std::filesystem::remove(scratch_file);
    fail("cannot size the scratch file {} to {} bytes: {}", scratch_file.string(), bytes,
         std::strerror(error));
  }
  void* map = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  const int error = errno;
  ::close(fd);  // the mapping keeps the file open
  if (map == MAP_FAILED) {
    std::filesystem::remove(scratch_file);
    fail("cannot map the scratch file {} ({} bytes): {}", scratch_file.string(), bytes,
         std::strerror(error));
  }
  mapped_ = map;
  mapped_bytes_ = bytes;
  file_ = scratch_file;
  data_ = static_cast<float*>(map);
}

FloatBuffer::~FloatBuffer() {
  release();
}

FloatBuffer::FloatBuffer(FloatBuffer&& other) noexcept {
  *this = std::move(other);
}

FloatBuffer& FloatBuffer::operator=(FloatBuffer&& other) noexcept {
  if (this == &other) return *this;
  release();
  heap_ = std::move(other.heap_);
  mapped_ = std::exchange(other.mapped_, nullptr);
  mapped_bytes_ = std::exchange(other.mapped_bytes_, 0);
  file_ = std::exchange(other.file_, {});
  count_ = std::exchange(other.count_, 0);
  data_ = mapped_ != nullptr ? static_cast<float*>(mapped_) : heap_.data();
  other.data_ = nullptr;
  return *this;
}

void FloatBuffer::release() noexcept {
  if (mapped_ != nullptr) {
    ::munmap(mapped_, mapped_bytes_);
    std::error_code ignored;
    std::filesystem::remove(file_, ignored);
  }
  mapped_ = nullptr;
  mapped_bytes_ = 0;
  file_.clear();
  heap_.clear();
  data_ = nullptr;
  count_ = 0;
}

}  // namespace lidarpr
