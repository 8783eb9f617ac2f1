#pragma once
/// \file
/// LZF decompression (the format of Marc Lehmann's liblzf, used by PCD binary_compressed),
/// bounds-checked at every step: corrupt or hostile input is a lidarpr::Error, never a read
/// or write outside the buffers.
///
/// The stream is a sequence of chunks, each starting with a control byte c:
/// - c < 32: a literal run, the next c + 1 bytes copied as they are;
/// - c >= 32: a back reference of length (c >> 5) + 2, where a length field of 7 is
///   extended by the next byte (7 + b + 2, up to 264), copied from `offset + 1` bytes back in
///   the output, offset = ((c & 31) << 8) | next byte.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lidarpr::data {

/// The most bytes `compressed_size` bytes of LZF can expand to: a 3-byte back reference
/// yields at most 264 bytes.
inline constexpr std::uint64_t kLzfMaxExpansion = 88;

/// Decompresses `size` bytes at `data`, which must expand to exactly `expected_size` bytes.
/// Throws lidarpr::Error (without a file name: the caller adds it) when the stream is
/// corrupt, ends early, or expands to more or fewer bytes.
std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* data, std::size_t size,
                                         std::size_t expected_size);

}  // namespace lidarpr::data
