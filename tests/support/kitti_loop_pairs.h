#pragma once
/// \file
/// The 17 real KITTI 00 loop pairs of ../shared (data/kitti/sequences/00/loop_pairs.txt)
/// with their scans, their reference relative pose and the relative pose of the official
/// KITTI poses, for the verification tests and benchmarks. Header-only: its users link
/// lidarpr::data.

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "data/poses.h"
#include "data/scan.h"
#include "data/scan_readers.h"
#include "support/pose_errors.h"

namespace lidarpr::testing {

struct KittiLoopPair {
  std::string candidate_frame, query_frame;  ///< "000094", "004524": i and j of the file
  double distance_m = 0;                     ///< The file's horizontal distance of the two
  data::Scan candidate, query;  ///< The raw scans (Velodyne frame); empty from the list alone
  /// The file's T_i_j (tx, ty, yaw from the SemanticKITTI-style poses): p_i = T * p_j, so
  /// the query's frame in the candidate's, the pose a registration should recover.
  Eigen::Isometry3d reference = Eigen::Isometry3d::Identity();
  /// The same from the official KITTI poses (camera poses moved to the LiDAR): what a
  /// recognizer with those poses as pose estimates starts from.
  Eigen::Isometry3d from_official_poses = Eigen::Isometry3d::Identity();
};

/// The pairs of the file, in its order (17 of them), without their scans. Throws
/// std::runtime_error when the file is unreadable or a line is not a pair.
inline std::vector<KittiLoopPair> read_kitti_loop_pair_list(const std::filesystem::path& shared) {
  const std::filesystem::path root = shared / "data/kitti";
  const auto poses = data::read_kitti_poses(root / "poses/00.txt");
  const auto Tr = data::read_kitti_calib_tr(root / "sequences/00/calib.txt");
  std::ifstream in(root / "sequences/00/loop_pairs.txt");
  if (!in) throw std::runtime_error("cannot read loop_pairs.txt under " + root.string());
  std::vector<KittiLoopPair> pairs;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    KittiLoopPair pair;
    double tx = 0, ty = 0, yaw_deg = 0;
    fields >> pair.candidate_frame >> pair.query_frame >> pair.distance_m >> tx >> ty >> yaw_deg;
    if (!fields) throw std::runtime_error("loop_pairs.txt: bad line '" + line + "'");
    pair.reference.linear() =
        Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pair.reference.translation() = Eigen::Vector3d(tx, ty, 0.0);
    const auto velodyne = [&](const std::string& frame) {
      return data::kitti_velodyne_pose(poses.at(std::stoul(frame)), Tr);
    };
    pair.from_official_poses =
        velodyne(pair.candidate_frame).inverse() * velodyne(pair.query_frame);
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

/// The pairs with their scans. Throws std::runtime_error as above, or lidarpr::Error for a
/// scan that is missing.
inline std::vector<KittiLoopPair> read_kitti_loop_pairs(const std::filesystem::path& shared) {
  auto pairs = read_kitti_loop_pair_list(shared);
  const auto folder = shared / "data/kitti/sequences/00/velodyne";
  for (auto& pair : pairs) {
    pair.candidate = data::read_kitti_scan(folder / (pair.candidate_frame + ".bin"));
    pair.query = data::read_kitti_scan(folder / (pair.query_frame + ".bin"));
  }
  return pairs;
}

}  // namespace lidarpr::testing
