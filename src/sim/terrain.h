#pragma once
/// \file
/// The ground as an analytic heightfield z = h(x, y): a gentle planar slope plus a few
/// long sinusoidal undulations. Rays are intersected by Lipschitz-bounded sphere tracing
/// (|grad h| <= L gives a safe step), then Newton refinement, so a flat plane is hit
/// exactly in one step.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "sim/geometry.h"

namespace lidarpr::sim {

class Terrain {
 public:
  struct Wave {
    double kx = 0, ky = 0;  ///< Wave vector [rad/m]
    double amplitude = 0;   ///< [m]
    double phase = 0;       ///< [rad]
  };

  /// A flat plane z = height.
  static Terrain flat(double height = 0.0);
  Terrain(double base, Eigen::Vector2d slope, std::vector<Wave> waves);

  double height(double x, double y) const;
  Eigen::Vector2d gradient(double x, double y) const;
  /// Upward unit normal at (x, y).
  Eigen::Vector3d normal(double x, double y) const;
  /// First crossing of the ray through the surface with t < t_max.
  std::optional<Intersection> intersect(const Ray& ray, double t_max) const;

 private:
  double base_;
  Eigen::Vector2d slope_;
  std::vector<Wave> waves_;
  double lipschitz_;  ///< Bound on |grad h|
};

}  // namespace lidarpr::sim
