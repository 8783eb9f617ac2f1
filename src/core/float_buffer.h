#pragma once
/// \file
/// A float array that lives on the heap when small and in a memory-mapped scratch file when
/// large: the trainer's descriptor banks (30k frames x 24576-D ViT-B NetVLAD = 2.9 GB) then
/// cost page cache, which the kernel can evict, instead of resident heap. No torch.

#include <cstddef>
#include <filesystem>
#include <vector>

namespace lidarpr {

class FloatBuffer {
 public:
  FloatBuffer() = default;
  /// `count` floats, zero-initialised; on the heap when count * 4 bytes <= memory_limit_bytes,
  /// else in a new file `scratch_file` (its folder must exist), mapped read-write and deleted
  /// again when the buffer goes. Throws lidarpr::Error naming the file when it cannot be
  /// created or mapped.
  FloatBuffer(std::size_t count, std::size_t memory_limit_bytes,
              const std::filesystem::path& scratch_file);
  ~FloatBuffer();
  FloatBuffer(FloatBuffer&& other) noexcept;
  FloatBuffer& operator=(FloatBuffer&& other) noexcept;
  FloatBuffer(const FloatBuffer&) = delete;
  FloatBuffer& operator=(const FloatBuffer&) = delete;

  float* data() { return data_; }
  const float* data() const { return data_; }
  std::size_t size() const { return count_; }
  /// True when the floats are in the mapped file.
  bool on_disk() const { return mapped_ != nullptr; }
  /// The scratch file (empty when on the heap).
  const std::filesystem::path& file() const { return file_; }

 private:
  void release() noexcept;

  std::vector<float> heap_;
  void* mapped_ = nullptr;
  std::size_t mapped_bytes_ = 0;
  std::filesystem::path file_;
  float* data_ = nullptr;
  std::size_t count_ = 0;
};

}  // namespace lidarpr
