#include "core/checksum.h"

#include <xxhash.h>

#include <fstream>
#include <vector>

#include "core/error.h"

namespace lidarpr {

std::uint64_t checksum64(const void* data, std::size_t size, std::uint64_t seed) {
  return XXH3_64bits_withSeed(data, size, seed);
}

std::string hex64(std::uint64_t value) {
  return fmt::format("{:016x}", value);
}

Checksum64::Checksum64() : state_(XXH3_createState()) {
  if (state_ == nullptr) throw std::bad_alloc();
  XXH3_64bits_reset(static_cast<XXH3_state_t*>(state_));
}

Checksum64::~Checksum64() {
  XXH3_freeState(static_cast<XXH3_state_t*>(state_));
}

Checksum64& Checksum64::update(const void* data, std::size_t size) {
  XXH3_64bits_update(static_cast<XXH3_state_t*>(state_), data, size);
  return *this;
}

std::uint64_t Checksum64::digest() const {
  return XXH3_64bits_digest(static_cast<XXH3_state_t*>(state_));
}

std::uint64_t checksum_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open '{}' to checksum it", path.string());
  Checksum64 sum;
  std::vector<char> chunk(1 << 20);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    sum.update(chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail("cannot read '{}' to checksum it", path.string());
  return sum.digest();
}

}  // namespace lidarpr
