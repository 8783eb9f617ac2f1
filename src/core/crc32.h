#pragma once
/// \file
/// The two reflected CRC-32 variants that file formats written here require: CRC-32 (IEEE
/// 802.3, polynomial 0xEDB88320, the checksum of ZIP entries and so of .npz files) and
/// CRC-32C (Castagnoli, 0x82F63B78, the checksum of TFRecord framing). Content hashes of
/// lidarpr's own files use XXH3 (core/checksum.h) instead.

#include <cstddef>
#include <cstdint>

namespace lidarpr {

/// CRC-32 as ZIP and zlib define it: crc32("123456789") = 0xCBF43926.
std::uint32_t crc32(const void* data, std::size_t size);

/// CRC-32C: crc32c("123456789") = 0xE3069283.
std::uint32_t crc32c(const void* data, std::size_t size);

}  // namespace lidarpr
