#pragma once
/// \file
/// A robot's recording as a list of topics and their messages, whatever the container:
/// ROS 1 bag 2.0 (ros1_bag.h), MCAP (mcap_file.h) or a ROS 2 sqlite3 bag (ros2_db3.h).
/// Opening reads the container's index (or scans the file once, one chunk in memory at a
/// time, where it has none); a message's bytes are read only when asked for, so a bag
/// larger than memory is read in the memory of one chunk.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace lidarpr::rosbag {

/// How a message's bytes are serialised.
enum class Encoding {
  kRos1,   ///< ROS 1 serialisation: little-endian, packed, strings and arrays u32-counted
  kCdr,    ///< OMG CDR (ROS 2): a 4-byte encapsulation header, then aligned fields
  kOther,  ///< anything else an MCAP channel may carry (json, protobuf, ...): not decoded
};

struct Topic {
  std::string name;  ///< "/velodyne_points"
  /// The message type as the container writes it: "sensor_msgs/PointCloud2" (ROS 1) or
  /// "sensor_msgs/msg/PointCloud2" (ROS 2); see message_type_name().
  std::string type;
  Encoding encoding = Encoding::kRos1;
  std::string encoding_text;  ///< as written (MCAP message_encoding, "ros1", "cdr"), for errors
  std::uint64_t message_count = 0;
  /// Log (receive) times of the first and last message [ns since the UNIX epoch]; 0 when
  /// the topic has no message.
  std::int64_t first_time_ns = 0;
  std::int64_t last_time_ns = 0;
};

/// "sensor_msgs/PointCloud2" for both "sensor_msgs/PointCloud2" and
/// "sensor_msgs/msg/PointCloud2": the one spelling the decoders compare against.
std::string message_type_name(std::string_view type);

/// Where one message lies. `block` and `offset` mean what the container says (a ROS 1
/// chunk's file position and the record's offset in the decompressed chunk; an MCAP
/// chunk's file position and the record's offset in it, or the record's file position
/// outside chunks; a db3 row id); users only pass the reference back to read().
struct MessageRef {
  std::uint32_t topic = 0;       ///< index into Recording::topics()
  std::uint64_t index = 0;       ///< the message's position among its topic's, 0-based
  std::int64_t log_time_ns = 0;  ///< receive time [ns since the UNIX epoch]
  std::uint64_t block = 0;
  std::uint64_t offset = 0;
  std::uint32_t file = 0;  ///< which file of a multi-file recording (ROS 2 split bags)
};

class Recording {
 public:
  virtual ~Recording() = default;
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  /// The path opened (a file, or a ROS 2 bag folder).
  const std::filesystem::path& path() const { return path_; }
  /// "ROS 1 bag", "MCAP", "ROS 2 sqlite3 bag": for messages and `dataset info`.
  virtual std::string_view container() const = 0;
  const std::vector<Topic>& topics() const { return topics_; }
  /// The index of the topic called `name`; throws lidarpr::Error naming the file and
  /// listing the topics it has when there is none.
  std::uint32_t topic_index(std::string_view name) const;
  /// "/points (sensor_msgs/PointCloud2), /odom (nav_msgs/Odometry)", or "none": for
  /// messages that tell a user which topics to name.
  std::string topic_list() const;
  /// Every message of `topic`, in log-time order (equal times in file order), without
  /// reading their bytes. Throws for a topic index out of range.
  virtual std::vector<MessageRef> messages(std::uint32_t topic) const = 0;
  /// The serialised bytes of one message (for CDR: with its 4-byte encapsulation header)
  /// into `out` (resized). Safe to call from several threads at once. Throws
  /// lidarpr::Error naming the file, the topic and the message index for a record that is
  /// truncated, lies beyond the file, or does not decompress.
  virtual void read(const MessageRef& message, std::vector<std::uint8_t>& out) const = 0;
  /// At most the first `max_bytes` of a message's bytes (all of them when it is shorter):
  /// what opening a sequence reads of each cloud for its header's stamp and frame, without
  /// reading or decompressing the rest where the container allows. Thread-safe; the errors
  /// of read() for what it reads. This default reads the whole message and cuts it (a .db3
  /// table without row ids falls back to it).
  virtual void read_prefix(const MessageRef& message, std::size_t max_bytes,
                           std::vector<std::uint8_t>& out) const;

 protected:
  explicit Recording(std::filesystem::path path) : path_(std::move(path)) {}
  std::vector<Topic> topics_;

 private:
  std::filesystem::path path_;
};

/// Opens a recording by its contents, not its name: a file starting with "#ROSBAG V2.0\n"
/// (ROS 1), with MCAP's magic, or with SQLite's header (a ROS 2 .db3), or a ROS 2 bag
/// folder (metadata.yaml and the .db3 or .mcap files it lists). Throws lidarpr::Error
/// naming the path and what it starts with for anything else.
std::unique_ptr<Recording> open_recording(const std::filesystem::path& path);

}  // namespace lidarpr::rosbag
