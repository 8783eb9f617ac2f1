#pragma once
/// \file
/// MCAP files (https://mcap.dev/spec, major version 0) as a Recording.
///
/// Layout: magic `89 4D 43 41 50 30 0D 0A`, the Header record, the data section (Schema,
/// Channel, Message and Chunk records, each Chunk followed by its Message Index records,
/// ending with Data End), an optional summary section (Schemas, Channels, Chunk Indexes,
/// Statistics, ...) and Summary Offset section, the Footer and the magic again. A record is
/// an opcode u8, a content length u64 and the content; integers are little-endian, strings
/// and maps u32-length-prefixed. Records of opcodes this reader does not use (attachments,
/// metadata, private records 0x80-0xFF) are skipped, as the specification requires.
///
/// Opening reads the summary when there is one (the footer's summary_start non-zero): its
/// Schemas, Channels and Chunk Indexes, and each chunk's Message Index records list the
/// messages without decompressing anything. Without a summary, or when the indexes do not
/// account for every message the Statistics record counts (messages outside chunks), the
/// data section is scanned once instead, one decompressed chunk in memory at a time. The
/// summary's CRC is checked when it has one; the data section's CRC is not (it would mean
/// reading the whole file), but each chunk's CRC is, when it is decompressed.
///
/// Topics: one per topic name (channels of one name are merged and must agree on schema
/// and encoding); Topic.type is the channel's schema name ("" for a channel without a
/// schema), Topic.encoding the channel's message_encoding ("ros1" -> kRos1, "cdr" -> kCdr,
/// anything else kOther). Message order is log_time, equal times in file order.
///
/// MessageRef: `block` is the Chunk record's file position and `offset` the Message
/// record's offset in the chunk's decompressed records; for a message outside chunks,
/// `block` is its Message record's file position and `offset` 0.
///
/// read() is thread-safe: it reads with pread, and each thread keeps the last chunk it
/// decompressed (so up to one chunk, at most kMaxChunkBytes, stays allocated per thread
/// that has read, until that thread reads another file's chunk). Chunks may be
/// uncompressed, "lz4" (LZ4 frame) or "zstd".
///
/// Every length, offset and count read from the file is checked against what remains
/// before anything is allocated; a hostile or damaged file is a lidarpr::Error naming the
/// file, the byte position and, from read(), the topic and message index.

#include <filesystem>
#include <memory>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

/// Opens the MCAP file at `path`; throws lidarpr::Error as described above.
std::unique_ptr<Recording> open_mcap(const std::filesystem::path& path);

}  // namespace lidarpr::rosbag
