#pragma once
/// \file
/// References for the rosbag tests that read a recording's messages without lidarpr's
/// message decoders: where a serialised sensor_msgs/PointCloud2 keeps its `data` (found by
/// a walker of the serialisation written here), every message of a recording by topic, and
/// the error that reading all of them gives.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rosbag/recording.h"

namespace lidarpr::testing {

/// Where a PointCloud2's `data` bytes lie in its serialised message.
struct CloudData {
  std::size_t offset = 0;
  std::size_t size = 0;
};

/// The `data` of the sensor_msgs/PointCloud2 `message` (`encoding` kRos1 or kCdr), found by
/// walking the fields before it as each serialisation lays them out: CDR aligns each
/// primitive to its size from the byte after the 4-byte encapsulation header (00 01:
/// little-endian, 00 00: big-endian), strings count their NUL; ROS 1 is packed
/// little-endian and its header starts with a u32 seq. Trusts the message (the writers beside
/// this file made it); a read past its end throws std::out_of_range.
CloudData point_cloud2_data(const std::vector<std::uint8_t>& message, rosbag::Encoding encoding);

/// Every message of every topic, by topic name: log times and bytes.
struct Listing {
  std::map<std::string, std::vector<std::int64_t>> times;
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> bytes;
};

/// Reads every message of `recording`, in each topic's order.
Listing listing(const rosbag::Recording& recording);

using OpenRecording =
    std::function<std::unique_ptr<rosbag::Recording>(const std::filesystem::path&)>;

/// Opens `path` with `open` and reads every message: the lidarpr::Error's message, or
/// "(no error)".
std::string error_reading(const OpenRecording& open, const std::filesystem::path& path);

/// read_prefix(ref, n) is the first n bytes of read(ref) (all of them for n beyond), for n
/// in 0, 1, 100, 4096, the size and 10 more, for the first, a middle and the last message
/// of each topic: from a recording `open` gives anew (its chunk in no cache, so the prefix
/// is read on its own) and from one that has just read the message. Then one recording
/// reads every message's first 4096 bytes in turn, and every message whole by read_prefix
/// (a prefix to a chunk's end loads the chunk whole, for the next messages).
void expect_prefixes_of_read(const std::function<std::unique_ptr<rosbag::Recording>()>& open);

}  // namespace lidarpr::testing
