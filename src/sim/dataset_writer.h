#pragma once
/// \file
/// Writes simulated sessions in the native layout of each reader
/// (../shared/docs/dataset-formats.md), every file atomically:
/// - KITTI:   <root>/sequences/<name>/{velodyne/NNNNNN.bin, calib.txt, times.txt},
///            <root>/poses/<name>.txt (3x4 T_w_cam0 = Tr * T_w_velo * Tr^-1, Tr of 00-02).
/// - NCLT:    <root>/<name>/velodyne_sync/<utime>.bin (<HHHBB, raw = (v + 100) / 0.005; the
///            real sensor is upside down, so the file holds (x, -y, -z - 1.03 m) of the z-up
///            sensor frame, as the real files do), <root>/ground_truth/groundtruth_<name>.csv
///            (utime, x, y, z, roll, pitch, heading of the body in NED with the body -> Velodyne
///            extrinsic H).
/// - HeLiPR:  <root>/<name>/LiDAR/Velodyne/<t_ns>.bin (22-byte records),
///            <root>/<name>/LiDAR_GT/Velodyne_gt.txt (t_ns x y z qx qy qz qw).
/// - generic: <root>/<name>/scans/NNNNNN.pcd (PCL, x y z intensity),
///            <root>/<name>/poses.txt (TUM: t x y z qx qy qz qw).
/// The world frame of the simulator is x, y horizontal, z up.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "data/scan.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"

namespace lidarpr::sim {

class DatasetWriter {
 public:
  virtual ~DatasetWriter() = default;
  /// Creates the folders of session `index` named `name` (a sequence id / date folder).
  virtual void begin_sequence(const std::string& name, std::size_t index) = 0;
  /// Writes frame `frame` taken at `time` [s from the session start]. Thread-safe for
  /// distinct frames of the current sequence.
  virtual void write_scan(std::size_t frame, double time, const data::Scan& scan) const = 0;
  /// Writes the poses, times and calibration of the current sequence.
  virtual void end_sequence(const std::vector<FramePose>& frames) = 0;
  /// Path of frame `frame`'s scan file in the current sequence.
  virtual std::filesystem::path scan_path(std::size_t frame, double time) const = 0;
};

std::unique_ptr<DatasetWriter> make_dataset_writer(DatasetFormat format,
                                                   const std::filesystem::path& root);

/// Record writers, one file each (atomic).
void write_kitti_scan(const std::filesystem::path& path, const data::Scan& scan);
void write_nclt_scan(const std::filesystem::path& path, const data::Scan& scan);
/// Needs ring and time per point.
void write_helipr_scan(const std::filesystem::path& path, const data::Scan& scan);
/// Binary PCD with fields x y z intensity (PCL; temp file + rename).
void write_pcd_scan(const std::filesystem::path& path, const data::Scan& scan);

/// The body -> Velodyne extrinsic H of NCLT (x, y, z, roll, pitch, yaw =
/// 0.002, -0.004, -0.957 m, 0.807, 0.166, -90.703 deg; R = Rz * Ry * Rx).
Eigen::Isometry3d nclt_body_to_velodyne();
/// Distance of the NCLT file origin from the optical centre along the spin axis [m]
/// (inferred from the real sample scan, see dataset-formats.md).
inline constexpr double kNcltOriginOffset = 1.03;
/// p_file = nclt_sensor_to_file() * p_sensor = (x, -y, -z - 1.03): the upside-down file axes.
Eigen::Isometry3d nclt_sensor_to_file();
/// NCLT's T_ned_body for a simulated z-up sensor pose: the world z-up frame maps to NED by
/// Rx(pi), T_ned_file = Rx(pi) * T_world_sensor * T_sensor_file, T_ned_body = T_ned_file * H^-1,
/// so a reader computing T_ned_body * H gets the pose of the file frame.
Eigen::Isometry3d nclt_body_pose(const Eigen::Isometry3d& T_world_sensor);
/// First scan time of session `index` in each format's clock.
std::uint64_t nclt_start_utime(std::size_t index);
std::uint64_t helipr_start_ns(std::size_t index);

}  // namespace lidarpr::sim
