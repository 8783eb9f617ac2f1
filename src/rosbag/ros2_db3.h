#pragma once
/// \file
/// One file of a ROS 2 bag in rosbag2's sqlite3 storage (a `.db3`) as a Recording.
///
/// The tables rosbag2_storage_default_plugins writes, of which this reader uses:
///   topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT, ...)
///   messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB)
/// with messages.timestamp the receive time [ns since the UNIX epoch] and data the
/// serialised message (for "cdr": with its 4-byte encapsulation header). Other tables and
/// columns (schema, metadata, offered_qos_profiles, type_description_hash) are ignored.
///
/// Topics are listed in topics.id order, with Topic.type as written
/// ("sensor_msgs/msg/PointCloud2") and the encoding from serialization_format ("cdr" ->
/// kCdr, "ros1" -> kRos1, anything else kOther); counts and first and last times come from
/// SQL. messages() runs `SELECT id, timestamp FROM messages WHERE topic_id = ? ORDER BY
/// timestamp, id`: MessageRef.block is the row id, `offset` and `file` are 0. read() reads
/// that row's data.
///
/// The database is opened read-only through one connection, which a mutex serialises:
/// messages() and read() are safe to call from several threads at once (their SQL runs
/// one at a time). A file that is not an SQLite 3 database, or lacks the tables or columns
/// above, is refused on opening; a row that vanished or belongs to another topic, on
/// reading. Every error is a lidarpr::Error naming the file (and the topic and message
/// index where there is one).

#include <filesystem>
#include <memory>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

/// Opens the rosbag2 sqlite3 file at `path`; throws lidarpr::Error as described above.
std::unique_ptr<Recording> open_ros2_db3(const std::filesystem::path& path);

}  // namespace lidarpr::rosbag
