#pragma once
/// \file
/// Content checksums (XXH3, 64 bit): record checksums in caches, config hashes, backbone
/// file identities. Chosen over CRC32 for speed: it runs at memory bandwidth, so verifying
/// a cached record costs less than reading it.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace lidarpr {

std::uint64_t checksum64(const void* data, std::size_t size, std::uint64_t seed = 0);
inline std::uint64_t checksum64(std::string_view text) {
  return checksum64(text.data(), text.size());
}

/// Checksum of a whole file, streamed.
std::uint64_t checksum_file(const std::filesystem::path& path);

/// 16 lower-case hex digits.
std::string hex64(std::uint64_t value);

/// Incremental checksum over several pieces (e.g. a header and a payload).
class Checksum64 {
 public:
  Checksum64();
  ~Checksum64();
  Checksum64(const Checksum64&) = delete;
  Checksum64& operator=(const Checksum64&) = delete;

  Checksum64& update(const void* data, std::size_t size);
  Checksum64& update(std::string_view text) { return update(text.data(), text.size()); }
  std::uint64_t digest() const;

 private:
  void* state_;
};

}  // namespace lidarpr
