#pragma once
/// \file
/// The chunk codecs of ROS 1 bags (bz2, lz4) and MCAP (lz4, zstd), each a whole buffer of
/// known decompressed size at a time (what both containers record per chunk), decompressed
/// whole or only its first bytes.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/enum_names.h"

namespace lidarpr::rosbag {

enum class Compression {
  kNone,
  kBz2,   ///< bzip2 stream (ROS 1 "bz2")
  kLz4,   ///< LZ4 frame format (ROS 1 "lz4", written by roslz4; MCAP "lz4")
  kZstd,  ///< Zstandard frame (MCAP "zstd")
};

inline const EnumNames<Compression>& compression_names() {
  static const EnumNames<Compression> names{{Compression::kNone, "none"},
                                            {Compression::kBz2, "bz2"},
                                            {Compression::kLz4, "lz4"},
                                            {Compression::kZstd, "zstd"}};
  return names;
}

/// The most a chunk may declare it decompresses to [bytes]: a hostile size is refused
/// before anything is allocated (bags write chunks of 768 KiB, MCAP of 4 MiB by default;
/// one cloud of a 128-beam sensor is under 30 MiB).
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 31;

/// Decompresses `size` bytes at `data` into `out`, which must come out exactly
/// `decompressed_size` bytes (resized; its capacity is reused across calls). Throws
/// lidarpr::Error beginning with `what` (e.g. "bag.bag: chunk at byte 4096") for a size
/// above kMaxChunkBytes, a corrupt stream, or one that decompresses to another size.
void decompress(Compression compression, const std::uint8_t* data, std::size_t size,
                std::uint64_t decompressed_size, std::vector<std::uint8_t>& out,
                std::string_view what);

/// The first min(`prefix_bytes`, `decompressed_size`) bytes of what decompress() gives, into
/// `out` (resized), decoding no further than they need: the streaming decoders stop once
/// they hold them (a codec decodes whole blocks: up to 1 MiB more for roslz4's lz4 frames,
/// 128 KiB for zstd, a 900 kB block for bzip2). The same checks as decompress() on what is
/// decoded: a declared size above kMaxChunkBytes (before allocating), a corrupt stream or
/// one that ends before the prefix; what lies after the prefix is not checked (a stream that
/// decompresses to more than declared, trailing garbage), unless the prefix is the whole
/// chunk: then this is decompress(). Throws lidarpr::Error beginning with `what`.
void decompress_prefix(Compression compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t decompressed_size, std::uint64_t prefix_bytes,
                       std::vector<std::uint8_t>& out, std::string_view what);

}  // namespace lidarpr::rosbag
