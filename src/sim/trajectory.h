#pragma once
/// \file
/// Trajectories: the road a world is built along and the drive over it (generated loops,
/// figure-eights and out-and-back routes, or a real KITTI poses file), sampled into the
/// LiDAR poses of each session.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/rng.h"
#include "sim/path.h"
#include "sim/sim_config.h"
#include "sim/terrain.h"

namespace lidarpr::sim {

/// The road centre line plus the drive along it: the drive's arc length and time at
/// each of its vertices (time non-decreasing).
struct BaseTrajectory {
  Path road;                    ///< The world is built along it
  Path drive;                   ///< Centre line as driven (laps, out and back)
  std::vector<double> drive_s;  ///< Arc length of the drive at sample k [m]
  std::vector<double> drive_t;  ///< Time at sample k [s]
};

/// One LiDAR frame of a session.
struct FramePose {
  double time = 0;  ///< From the session start [s]
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  double s = 0;  ///< Arc length along the drive [m]
};

/// Builds the base trajectory from `config` (generated shapes use `rng`).
BaseTrajectory make_base_trajectory(const TrajectoryConfig& config, Rng rng);

/// KITTI camera poses (3x4 per line) converted to LiDAR poses with the Tr of sequences
/// 00-02: T_w_velo = Tr^-1 * P * Tr. Throws lidarpr::Error naming the file and line.
std::vector<Eigen::Isometry3d> read_kitti_camera_poses(const std::string& path);

/// The KITTI Tr (Velodyne -> rectified cam0) of sequences 00-02.
Eigen::Isometry3d kitti_tr_00_02();

/// Frames of one session: spacing by distance or time, reversed if asked, driven in the
/// right lane plus `session.lateral_offset`, on the terrain at `mount_height` with the
/// terrain's pitch and roll. `rng` sets the sampling phase and a small lateral wander.
std::vector<FramePose> session_frames(const BaseTrajectory& base, const TrajectoryConfig& config,
                                      const SessionConfig& session, const Terrain& terrain,
                                      double mount_height, double road_width, bool first_session,
                                      Rng rng);

}  // namespace lidarpr::sim
