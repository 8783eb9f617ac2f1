#pragma once
/// \file
/// How far apart two relative poses are, for the registration tests and benchmarks.

#include <Eigen/Geometry>
#include <cmath>
#include <utility>

namespace lidarpr::testing {

/// Translation [m] and rotation angle [deg] of a^-1 * b.
inline std::pair<double, double> pose_error(const Eigen::Isometry3d& a,
                                            const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d delta = a.inverse() * b;
  return {delta.translation().norm(), Eigen::AngleAxisd(delta.linear()).angle() * 180.0 / M_PI};
}

/// Horizontal translation [m] and yaw [deg] between two relative poses: the components
/// the KITTI loop pairs' reference holds (its z, roll and pitch are zero, the real ones are
/// not: KITTI 00's roads are not flat, so a full 3-D comparison would count the slope as
/// error).
struct PlanarError {
  double translation_m = 0, yaw_deg = 0;
};
inline PlanarError planar_error(const Eigen::Isometry3d& estimate,
                                const Eigen::Isometry3d& reference) {
  const auto yaw = [](const Eigen::Isometry3d& T) {
    return std::atan2(T.linear()(1, 0), T.linear()(0, 0));
  };
  const double dyaw = std::remainder(yaw(estimate) - yaw(reference), 2 * M_PI);
  return {(estimate.translation() - reference.translation()).head<2>().norm(),
          std::abs(dyaw) * 180.0 / M_PI};
}

}  // namespace lidarpr::testing
