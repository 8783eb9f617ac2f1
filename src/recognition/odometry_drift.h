#pragma once
/// \file
/// Pose estimates for replays: the ground truth degraded by a seeded random walk, as a
/// robot's odometry drifts. Each step's true relative motion gets a translation error of
/// std translation_noise * |step| per axis and a yaw error of std yaw_noise_deg_per_m *
/// |step|, plus the systematic part (a scale error of the translation, a yaw bias per metre),
/// and the errors accumulate: estimate_k = estimate_{k-1} * noisy(step_k).

#include <Eigen/Geometry>
#include <optional>

#include "core/rng.h"
#include "recognition/loop_config.h"

namespace lidarpr::recognition {

class OdometryDrift {
 public:
  OdometryDrift(OdometryDriftConfig config, Rng rng);

  /// The estimate for the next frame, whose true pose is `T_world_sensor`. The first
  /// frame's estimate is its true pose.
  Eigen::Isometry3d next(const Eigen::Isometry3d& T_world_sensor);

 private:
  OdometryDriftConfig config_;
  Rng rng_;
  std::optional<Eigen::Isometry3d> previous_truth_;
  Eigen::Isometry3d estimate_ = Eigen::Isometry3d::Identity();
};

}  // namespace lidarpr::recognition
