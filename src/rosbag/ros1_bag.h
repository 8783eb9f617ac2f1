#pragma once
/// \file
/// ROS 1 bags, format 2.0 (http://wiki.ros.org/Bags/Format/2.0), as a Recording.
///
/// The file is "#ROSBAG V2.0\n" and records, each `header_len` u32, a header of fields
/// (`field_len` u32, "name=value"), `data_len` u32 and the data; every integer
/// little-endian. The bag header record (op 0x03) gives `index_pos`, where the index
/// section starts: one connection record (op 0x07: topic, and a connection header with the
/// type) per connection and one chunk info record (op 0x06) per chunk. After each chunk
/// record (op 0x05: compression none, bz2 or lz4, decompressed size) come its index data
/// records (op 0x04), one per connection: each message's time and offset in the
/// decompressed chunk, where its message data record (op 0x02) lies.
///
/// Opening reads those records only, and seeks past every chunk's data, so that it costs
/// the index, not the bag. A MessageRef's `block` is the chunk record's file position and
/// `offset` the message data record's offset in the decompressed chunk. read() decompresses
/// the chunk once per thread for consecutive messages of one chunk (a per-thread cache of
/// the last chunk: memory stays one chunk per thread) and is safe from several threads.
///
/// Every length and count is checked against the bytes that remain (in the file or the
/// decompressed chunk) before anything is allocated; a hostile or truncated bag is a
/// lidarpr::Error naming the file, the byte position, and where it applies the topic and
/// the message index. Not read: format 1.2 and older, encrypted bags (`rosbag decrypt`),
/// bags without an index (`rosbag reindex` writes one).

#include <filesystem>
#include <memory>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

/// Opens the ROS 1 bag at `path` and reads its index. Throws lidarpr::Error naming the file
/// for anything but an indexed, unencrypted bag of format 2.0.
std::unique_ptr<Recording> open_ros1_bag(const std::filesystem::path& path);

}  // namespace lidarpr::rosbag
