#include "core/npz.h"

#include <cstdint>
#include <limits>

#include "core/atomic_file.h"
#include "core/crc32.h"
#include "core/error.h"

namespace lidarpr {
namespace {

// PKWARE APPNOTE 6.3.x, sections 4.3.7 (local file header), 4.3.12 (central directory
// header) and 4.3.16 (end of central directory record). Every field is little-endian.
constexpr std::uint32_t kLocalHeader = 0x04034b50u;
constexpr std::uint32_t kCentralHeader = 0x02014b50u;
constexpr std::uint32_t kEndOfCentralDirectory = 0x06054b50u;
constexpr std::uint16_t kVersion = 20;  // 2.0: stored entries in folders, no ZIP64
constexpr std::uint16_t kStored = 0;
constexpr std::uint16_t kDosTime = 0;                           // 00:00:00
constexpr std::uint16_t kDosDate = (0u << 9) | (1u << 5) | 1u;  // 1980-01-01

void put16(std::string& out, std::uint16_t value) {
  out.push_back(static_cast<char>(value & 0xFFu));
  out.push_back(static_cast<char>(value >> 8));
}

void put32(std::string& out, std::uint32_t value) {
  for (int shift = 0; shift < 32; shift += 8)
    out.push_back(static_cast<char>((value >> shift) & 0xFFu));
}

std::uint32_t zip32(std::size_t value, const char* what) {
  if (value > std::numeric_limits<std::uint32_t>::max()) {
    fail("npz archive: {} of {} bytes needs ZIP64, which is not written", what, value);
  }
  return static_cast<std::uint32_t>(value);
}

/// The fields that the local and the central header share, from "version needed" on.
void put_entry_fields(std::string& out, std::uint32_t crc, std::uint32_t size,
                      std::uint16_t name_size) {
  put16(out, kVersion);  // version needed to extract
  put16(out, 0);         // flags
  put16(out, kStored);
  put16(out, kDosTime);
  put16(out, kDosDate);
  put32(out, crc);
  put32(out, size);  // compressed size
  put32(out, size);  // uncompressed size
  put16(out, name_size);
  put16(out, 0);  // extra field length
}

}  // namespace

std::string encode_npz(const std::vector<NpzEntry>& entries) {
  if (entries.size() > std::numeric_limits<std::uint16_t>::max()) {
    fail("npz archive: {} entries, at most 65535 are written", entries.size());
  }
  std::string archive, directory;
  for (const NpzEntry& entry : entries) {
    const std::string name = entry.name + ".npy";
    if (name.size() > std::numeric_limits<std::uint16_t>::max()) {
      fail("npz archive: entry name of {} bytes is too long", name.size());
    }
    const auto name_size = static_cast<std::uint16_t>(name.size());
    const std::uint32_t crc = crc32(entry.npy.data(), entry.npy.size());
    const std::uint32_t size = zip32(entry.npy.size(), "an entry");
    const std::uint32_t offset = zip32(archive.size(), "the archive");

    put32(archive, kLocalHeader);
    put_entry_fields(archive, crc, size, name_size);
    archive += name;
    archive += entry.npy;

    put32(directory, kCentralHeader);
    put16(directory, kVersion);  // version made by (MS-DOS attributes)
    put_entry_fields(directory, crc, size, name_size);
    put16(directory, 0);  // file comment length
    put16(directory, 0);  // disk number start
    put16(directory, 0);  // internal attributes
    put32(directory, 0);  // external attributes
    put32(directory, offset);
    directory += name;
  }
  const std::uint32_t directory_offset = zip32(archive.size(), "the archive");
  const std::uint32_t directory_size = zip32(directory.size(), "the central directory");
  archive += directory;
  zip32(archive.size(), "the archive");
  const auto count = static_cast<std::uint16_t>(entries.size());
  put32(archive, kEndOfCentralDirectory);
  put16(archive, 0);  // this disk
  put16(archive, 0);  // disk of the central directory
  put16(archive, count);
  put16(archive, count);
  put32(archive, directory_size);
  put32(archive, directory_offset);
  put16(archive, 0);  // comment length
  return archive;
}

void write_npz(const std::filesystem::path& path, const std::vector<NpzEntry>& entries) {
  atomic_write_file(path, encode_npz(entries));
}

}  // namespace lidarpr
