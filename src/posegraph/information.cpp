#include "posegraph/information.h"

#include <cmath>

#include "core/error.h"

namespace lidarpr::posegraph {
namespace {

constexpr double kRadiansPerDegree = M_PI / 180.0;

Matrix6d diagonal_information(double sigma_translation_m, double sigma_rotation_rad) {
  Matrix6d information = Matrix6d::Zero();
  information.diagonal().head<3>().setConstant(1.0 / (sigma_translation_m * sigma_translation_m));
  information.diagonal().tail<3>().setConstant(1.0 / (sigma_rotation_rad * sigma_rotation_rad));
  return information;
}

}  // namespace

Matrix6d odometry_information(const Eigen::Isometry3d& step, const OdometryNoiseModel& model) {
  const double d = step.translation().norm();
  return diagonal_information(
      model.translation_per_m * d + model.min_translation_m,
      (model.rotation_deg_per_m * d + model.min_rotation_deg) * kRadiansPerDegree);
}

Matrix6d closure_information(double fitness_m2, const ClosureNoiseModel& model) {
  if (!(fitness_m2 >= 0) || !std::isfinite(fitness_m2)) {
    fail("a closure's fitness must be a finite mean squared distance >= 0, got {}", fitness_m2);
  }
  const double sigma = std::max(model.min_translation_m, std::sqrt(fitness_m2));
  return diagonal_information(sigma, sigma / model.lever_m);
}

}  // namespace lidarpr::posegraph
