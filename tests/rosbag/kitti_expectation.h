#pragma once
/// \file
/// What a recording of the KITTI 00 sample must read back as, computed in the tests from
/// the KITTI files themselves (not through lidarpr's readers): each scan's raw float32
/// records, its stamp (times.txt + the writers' base epoch) and the Velodyne's pose
/// (KITTI's devkit: T_world_velo = Tr^-1 * T_world_cam0 * Tr).

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lidarpr::testing {

/// tests/rosbag/kitti_source.py's BASE_EPOCH_S.
inline constexpr std::int64_t kKittiBaseEpochSeconds = 1317646000;
/// The frames of ../shared's KITTI 00 sample.
inline constexpr std::size_t kFrames = 34;
/// kitti_source.py's POSE_OFFSET_NS: the writers' second pose sample of each frame.
inline constexpr std::int64_t kPoseOffsetNs = 50'000'000;

struct KittiFrame {
  int frame_id = 0;
  std::filesystem::path bin;  ///< the scan's .bin file
  std::int64_t stamp_ns = 0;
  std::vector<float> records;  ///< x, y, z, reflectance per point, as in the .bin file
  Eigen::Isometry3d T_world_velo = Eigen::Isometry3d::Identity();
};

/// The frames of <shared>/data/kitti sequence 00 in frame order (the first `limit`); stamps
/// rounded to ns half to even, as the writers' Python round() does.
std::vector<KittiFrame> kitti_frames(const std::filesystem::path& shared, std::size_t limit = 1000);

/// A file's bytes ("" when it cannot be read).
std::string file_bytes(const std::filesystem::path& path);

}  // namespace lidarpr::testing
