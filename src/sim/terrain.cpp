#include "sim/terrain.h"

#include <cmath>

namespace lidarpr::sim {

Terrain Terrain::flat(double height) {
  return Terrain(height, Eigen::Vector2d::Zero(), {});
}

Terrain::Terrain(double base, Eigen::Vector2d slope, std::vector<Wave> waves)
    : base_(base), slope_(slope), waves_(std::move(waves)) {
  lipschitz_ = slope_.norm();
  for (const auto& w : waves_) lipschitz_ += std::abs(w.amplitude) * std::hypot(w.kx, w.ky);
}

double Terrain::height(double x, double y) const {
  double h = base_ + slope_.x() * x + slope_.y() * y;
  for (const auto& w : waves_) h += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
  return h;
}

Eigen::Vector2d Terrain::gradient(double x, double y) const {
  Eigen::Vector2d g = slope_;
  for (const auto& w : waves_) {
    const double c = w.amplitude * std::cos(w.kx * x + w.ky * y + w.phase);
    g += Eigen::Vector2d(c * w.kx, c * w.ky);
  }
  return g;
}

Eigen::Vector3d Terrain::normal(double x, double y) const {
  const Eigen::Vector2d g = gradient(x, y);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

std::optional<Intersection> Terrain::intersect(const Ray& ray, double t_max) const {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.direction;
  const double horizontal = std::hypot(d.x(), d.y());
  // gap(t) = z(t) - h(xy(t)) falls at most this fast per metre along the ray.
  const double fall_rate = lipschitz_ * horizontal - d.z();
  if (fall_rate <= 0) return std::nullopt;
  auto gap_at = [&](double t) {
    return o.z() + t * d.z() - height(o.x() + t * d.x(), o.y() + t * d.y());
  };
  double t = 0;
  double gap = gap_at(t);
  if (gap <= 0) return std::nullopt;  // Origin below the surface: no visible ground.
  // Safe steps until close, then Newton (converges quadratically on the smooth surface);
  // if Newton stalls (grazing ray), finish with safe steps to a tight tolerance.
  auto safe_steps = [&](double tolerance) {
    for (int iteration = 0; iteration < 512 && gap > tolerance; ++iteration) {
      t += gap / fall_rate;
      if (t >= t_max) return false;
      gap = gap_at(t);
    }
    return gap <= tolerance;
  };
  if (!safe_steps(0.3)) return std::nullopt;
  const double t_safe = t, gap_safe = gap;
  for (int iteration = 0; iteration < 8 && std::abs(gap) > 1e-9; ++iteration) {
    const Eigen::Vector2d g = gradient(o.x() + t * d.x(), o.y() + t * d.y());
    const double slope = d.z() - g.x() * d.x() - g.y() * d.y();
    if (slope >= 0) break;
    t -= gap / slope;
    gap = gap_at(t);
  }
  if (std::abs(gap) > 1e-6 || t < t_safe) {  // safe steps never pass the first crossing
    t = t_safe, gap = gap_safe;
    if (!safe_steps(1e-7)) return std::nullopt;
  }
  if (t <= 0 || t >= t_max) return std::nullopt;
  const Eigen::Vector3d p = o + t * d;
  return Intersection{t, normal(p.x(), p.y())};
}

}  // namespace lidarpr::sim
