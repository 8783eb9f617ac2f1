// Which container a path holds, by its first bytes: each container's magic, never the
// file name (a bag renamed .dat still opens; a KITTI .bin named .bag is refused by name).
#include <fmt/format.h>

#include <cctype>
#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"
#include "rosbag/mcap_file.h"
#include "rosbag/recording.h"
#include "rosbag/ros1_bag.h"
#include "rosbag/ros2_db3.h"
#include "rosbag/ros2_folder.h"

namespace lidarpr::rosbag {
namespace {

constexpr char kRos1Magic[] = "#ROSBAG V2.0\n";
constexpr unsigned char kMcapMagic[] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr char kSqliteMagic[] = "SQLite format 3";  // followed by a NUL

/// The first bytes as text a reader can recognise ("#ROSBAG V1.2", "\x7fELF").
std::string shown(const unsigned char* bytes, std::size_t count) {
  std::string text;
  for (std::size_t i = 0; i < count; ++i) {
    const unsigned char c = bytes[i];
    text += std::isprint(c) ? std::string(1, static_cast<char>(c)) : fmt::format("\\x{:02x}", c);
  }
  return text;
}

}  // namespace

std::unique_ptr<Recording> open_recording(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return open_ros2_folder(path);
  const RegularFile file(path, "recording");
  unsigned char head[16] = {};
  const std::size_t count = static_cast<std::size_t>(std::min<std::uint64_t>(file.size(), 16));
  if (count > 0) file.read_at(0, head, count);
  if (count >= sizeof(kRos1Magic) - 1 &&
      std::memcmp(head, kRos1Magic, sizeof(kRos1Magic) - 1) == 0) {
    return open_ros1_bag(path);
  }
  if (count >= sizeof(kMcapMagic) && std::memcmp(head, kMcapMagic, sizeof(kMcapMagic)) == 0) {
    return open_mcap(path);
  }
  if (count >= sizeof(kSqliteMagic) && std::memcmp(head, kSqliteMagic, sizeof(kSqliteMagic)) == 0) {
    return open_ros2_db3(path);
  }
  if (count >= 9 && std::memcmp(head, "#ROSBAG V", 9) == 0) {
    fail(
        "{} is a ROS bag of another version ({}): lidarpr reads bag format 2.0 (ROS 1 since "
        "Groovy); `rosbag fix` upgrades older bags",
        path.string(), shown(head, std::min<std::size_t>(count, 12)));
  }
  fail(
      "{} is not a recording lidarpr reads: it starts with \"{}\", not with a ROS 1 bag's "
      "\"#ROSBAG V2.0\", MCAP's magic or SQLite's header (a ROS 2 .db3); a ROS 2 bag folder "
      "holds metadata.yaml",
      path.string(), shown(head, count));
}

}  // namespace lidarpr::rosbag
