#pragma once
/// \file
/// The ground truth of a map's entries, which a replay saves beside the map (`lidarpr loop
/// --save-map`) to judge the next replay's closures. Not a file of the map itself (a map
/// without it loads), but validated with it (PlaceMap::load).

#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <vector>

namespace lidarpr::recognition {

/// The ground truth of a map's entries, in id order: positions, and full poses where known
/// (none for an entry of a map saved with positions only).
struct EntryTruth {
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::optional<Eigen::Isometry3d>> poses;
  void push_back(const Eigen::Isometry3d& T) {
    positions.push_back(T.translation());
    poses.emplace_back(T);
  }
};

/// ground_truth_poses.npy: [N, 12] float64, each entry's pose as KITTI's 3x4 row-major, or
/// [N, 3] positions (maps saved before the poses were).
inline constexpr const char* kMapGroundTruthFile = "ground_truth_poses.npy";

/// The ground truth saved in map folder `dir` for its `entries` entries; std::nullopt when it
/// has none. Throws lidarpr::Error naming the file for another shape or dtype, a value that
/// is not finite, or a pose that is not rigid (data::rigid_defect).
std::optional<EntryTruth> read_map_ground_truth(const std::filesystem::path& dir,
                                                std::size_t entries);
/// Writes `truth` into map folder `dir`: full poses when every entry has one, else positions.
void write_map_ground_truth(const std::filesystem::path& dir, const EntryTruth& truth);

}  // namespace lidarpr::recognition
