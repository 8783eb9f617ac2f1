#include "recognition/odometry_drift.h"

#include <cmath>

namespace lidarpr::recognition {

OdometryDrift::OdometryDrift(OdometryDriftConfig config, Rng rng)
    : config_(config), rng_(std::move(rng)) {}

Eigen::Isometry3d OdometryDrift::next(const Eigen::Isometry3d& T_world_sensor) {
  if (!previous_truth_) {
    previous_truth_ = T_world_sensor;
    estimate_ = T_world_sensor;
    return estimate_;
  }
  Eigen::Isometry3d step = previous_truth_->inverse() * T_world_sensor;
  const double moved = step.translation().norm();
  const double sigma_t = config_.translation_noise * moved;
  step.translation() =
      step.translation() * (1.0 + config_.scale_error) +
      Eigen::Vector3d(rng_.normal(0, sigma_t), rng_.normal(0, sigma_t), rng_.normal(0, sigma_t));
  const double yaw =
      (rng_.normal(0, config_.yaw_noise_deg_per_m * moved) + config_.yaw_bias_deg_per_m * moved) *
      M_PI / 180.0;
  step.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  previous_truth_ = T_world_sensor;
  estimate_ = estimate_ * step;
  // Re-orthonormalised: ground-truth files round their rotations (KITTI's to about 1e-6),
  // and a thousand products of them are no longer a rotation a pose graph accepts.
  estimate_.linear() = Eigen::Quaterniond(estimate_.rotation()).normalized().toRotationMatrix();
  return estimate_;
}

}  // namespace lidarpr::recognition
