#include "core/crc32.h"

#include <array>

namespace lidarpr {
namespace {

/// Slicing-by-8 (Kounavis and Berry, Intel 2005): table k holds the CRC of a byte followed by
/// k zero bytes, so eight table lookups advance the CRC by eight bytes at once; about 5x the
/// byte-at-a-time loop (an MCAP chunk of 2 MB: 4 ms -> under 1 ms on this machine).
using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

Tables make_tables(std::uint32_t reflected_polynomial) {
  Tables tables{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 1u) ? (crc >> 1) ^ reflected_polynomial : crc >> 1;
    tables[0][i] = crc;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (std::uint32_t i = 0; i < 256; ++i) {
      const std::uint32_t previous = tables[k - 1][i];
      tables[k][i] = (previous >> 8) ^ tables[0][previous & 0xFFu];
    }
  }
  return tables;
}

/// Four bytes as the little-endian number the reflected CRC consumes them as (whatever the
/// host's byte order; a single load on x86 and ARM).
std::uint32_t little_endian_32(const unsigned char* bytes) {
  return std::uint32_t{bytes[0]} | std::uint32_t{bytes[1]} << 8 | std::uint32_t{bytes[2]} << 16 |
         std::uint32_t{bytes[3]} << 24;
}

std::uint32_t reflected_crc(const Tables& t, const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::uint32_t crc = 0xFFFFFFFFu;
  for (; size >= 8; bytes += 8, size -= 8) {
    const std::uint32_t low = little_endian_32(bytes) ^ crc;
    const std::uint32_t high = little_endian_32(bytes + 4);
    crc = t[7][low & 0xFFu] ^ t[6][(low >> 8) & 0xFFu] ^ t[5][(low >> 16) & 0xFFu] ^
          t[4][low >> 24] ^ t[3][high & 0xFFu] ^ t[2][(high >> 8) & 0xFFu] ^
          t[1][(high >> 16) & 0xFFu] ^ t[0][high >> 24];
  }
  for (; size > 0; ++bytes, --size) crc = t[0][(crc ^ *bytes) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size) {
  static const Tables tables = make_tables(0xEDB88320u);
  return reflected_crc(tables, data, size);
}

std::uint32_t crc32c(const void* data, std::size_t size) {
  static const Tables tables = make_tables(0x82F63B78u);
  return reflected_crc(tables, data, size);
}

}  // namespace lidarpr
