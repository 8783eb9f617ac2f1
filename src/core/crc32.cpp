#include "core/crc32.h"

#include <array>

namespace lidarpr {
namespace {

using Table = std::array<std::uint32_t, 256>;

Table make_table(std::uint32_t reflected_polynomial) {
  Table table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 1u) ? (crc >> 1) ^ reflected_polynomial : crc >> 1;
    table[i] = crc;
  }
  return table;
}

std::uint32_t reflected_crc(const Table& table, const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ bytes[i]) & 0xFFu] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size) {
  static const Table table = make_table(0xEDB88320u);
  return reflected_crc(table, data, size);
}

std::uint32_t crc32c(const void* data, std::size_t size) {
  static const Table table = make_table(0x82F63B78u);
  return reflected_crc(table, data, size);
}

}  // namespace lidarpr
