#include "sim/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/rng.h"
#include "sim/surface.h"

namespace lidarpr::sim {
namespace {

// Slab test in the box frame; `normal` is the entered (or, from inside, exited) face.
std::optional<Intersection> intersect_box(const Primitive& box, const Ray& ray, double t_min,
                                          double t_max, double c, double s) {
  const Eigen::Vector3d rel = ray.origin - box.center;
  const Eigen::Vector3d o(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Eigen::Vector3d d(c * ray.direction.x() + s * ray.direction.y(),
                          -s * ray.direction.x() + c * ray.direction.y(), ray.direction.z());
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int axis_near = 0, axis_far = 0;
  double sign_near = 1, sign_far = 1;
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(d[axis]) < 1e-12) {
      if (std::abs(o[axis]) > box.half[axis]) return std::nullopt;
      continue;
    }
    const double inv = 1.0 / d[axis];
    double t0 = (-box.half[axis] - o[axis]) * inv;
    double t1 = (box.half[axis] - o[axis]) * inv;
    // Entering through the face whose outward normal opposes the ray.
    double s0 = d[axis] > 0 ? -1.0 : 1.0;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis_near = axis;
      sign_near = s0;
    }
    if (t1 < t_far) {
      t_far = t1;
      axis_far = axis;
      sign_far = -s0;
    }
  }
  if (t_near > t_far) return std::nullopt;
  double t;
  int axis;
  double sign;
  if (t_near > t_min) {
    t = t_near, axis = axis_near, sign = sign_near;
  } else if (t_far > t_min) {
    t = t_far, axis = axis_far, sign = sign_far;
  } else {
    return std::nullopt;
  }
  if (t >= t_max) return std::nullopt;
  Eigen::Vector3d local = Eigen::Vector3d::Zero();
  local[axis] = sign;
  const Eigen::Vector3d normal(c * local.x() - s * local.y(), s * local.x() + c * local.y(),
                               local.z());
  return Intersection{t, normal};
}

std::optional<Intersection> intersect_cylinder(const Primitive& cyl, const Ray& ray, double t_min,
                                               double t_max) {
  const double r = cyl.half.x();
  const double z_low = cyl.center.z() - cyl.half.z(), z_high = cyl.center.z() + cyl.half.z();
  const double ox = ray.origin.x() - cyl.center.x(), oy = ray.origin.y() - cyl.center.y();
  const Eigen::Vector3d& d = ray.direction;
  double best = t_max;
  Eigen::Vector3d best_normal;
  bool found = false;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-14) {
    const double b = ox * d.x() + oy * d.y();
    const double c = ox * ox + oy * oy - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double root = std::sqrt(disc);
      for (double t : {(-b - root) / a, (-b + root) / a}) {
        if (t <= t_min || t >= best) continue;
        const double z = ray.origin.z() + t * d.z();
        if (z < z_low || z > z_high) continue;
        best = t;
        best_normal = Eigen::Vector3d(ox + t * d.x(), oy + t * d.y(), 0).normalized();
        found = true;
        break;
      }
    }
  }
  if (std::abs(d.z()) > 1e-14) {
    for (double z_cap : {z_low, z_high}) {
      const double t = (z_cap - ray.origin.z()) / d.z();
      if (t <= t_min || t >= best) continue;
      const double x = ox + t * d.x(), y = oy + t * d.y();
      if (x * x + y * y > r * r) continue;
      best = t;
      best_normal = Eigen::Vector3d(0, 0, z_cap == z_high ? 1.0 : -1.0);
      found = true;
    }
  }
  if (!found) return std::nullopt;
  return Intersection{best, best_normal};
}

// Scales space so the ellipsoid becomes the unit sphere, solves there.
std::optional<Intersection> intersect_ellipsoid(const Primitive& ell, const Ray& ray, double t_min,
                                                double t_max) {
  const Eigen::Vector3d o = (ray.origin - ell.center).cwiseQuotient(ell.half);
  const Eigen::Vector3d d = ray.direction.cwiseQuotient(ell.half);
  const double a = d.squaredNorm();
  const double b = o.dot(d);
  const double c = o.squaredNorm() - 1.0;
  const double disc = b * b - a * c;
  if (disc < 0) return std::nullopt;
  const double root = std::sqrt(disc);
  for (double t : {(-b - root) / a, (-b + root) / a}) {
    if (t <= t_min || t >= t_max) continue;
    const Eigen::Vector3d p = o + t * d;
    const Eigen::Vector3d normal = p.cwiseQuotient(ell.half).normalized();
    return Intersection{t, normal};
  }
  return std::nullopt;
}

// The ray's interval [t_near, t_far] inside a box or an ellipsoid (empty when near > far).
std::pair<double, double> shape_interval(const Primitive& p, const Ray& ray, double c, double s) {
  constexpr double kEmpty = std::numeric_limits<double>::infinity();
  if (p.shape == Shape::kEllipsoid) {
    const Eigen::Vector3d o = (ray.origin - p.center).cwiseQuotient(p.half);
    const Eigen::Vector3d d = ray.direction.cwiseQuotient(p.half);
    const double a = d.squaredNorm(), b = o.dot(d), q = o.squaredNorm() - 1.0;
    const double disc = b * b - a * q;
    if (disc < 0) return {kEmpty, -kEmpty};
    const double root = std::sqrt(disc);
    return {(-b - root) / a, (-b + root) / a};
  }
  const Eigen::Vector3d rel = ray.origin - p.center;
  const Eigen::Vector3d o(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Eigen::Vector3d d(c * ray.direction.x() + s * ray.direction.y(),
                          -s * ray.direction.x() + c * ray.direction.y(), ray.direction.z());
  double t_near = -kEmpty, t_far = kEmpty;
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(d[axis]) < 1e-12) {
      if (std::abs(o[axis]) > p.half[axis]) return {kEmpty, -kEmpty};
      continue;
    }
    double t0 = (-p.half[axis] - o[axis]) / d[axis], t1 = (p.half[axis] - o[axis]) / d[axis];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
  }
  return {t_near, t_far};
}

bool inside_shape(const Primitive& p, const Eigen::Vector3d& x, double c, double s) {
  const Eigen::Vector3d rel = x - p.center;
  if (p.shape == Shape::kEllipsoid) return rel.cwiseQuotient(p.half).squaredNorm() <= 1.0;
  const double u = c * rel.x() + s * rel.y(), v = -s * rel.x() + c * rel.y();
  return std::abs(u) <= p.half.x() && std::abs(v) <= p.half.y() && std::abs(rel.z()) <= p.half.z();
}

// Walks the lattice cells the ray crosses inside the shape (3-D Amanatides-Woo), in order of
// distance; a sphere lies wholly inside its cell, so the first sphere hit (inside the shape)
// is the closest.
std::optional<Intersection> intersect_scatter(const Primitive& p, const Ray& ray, double t_min,
                                              double t_max, double c, double s) {
  const auto [t_near, t_far] = shape_interval(p, ray, c, s);
  const double t_start = std::max(t_near, t_min), t_end = std::min(t_far, t_max);
  if (!(t_start < t_end)) return std::nullopt;
  const double g = p.grain;
  const Eigen::Vector3d start = ray.origin + t_start * ray.direction;
  std::int64_t cell[3];
  double next[3], delta[3];
  int step[3];
  for (int a = 0; a < 3; ++a) {
    cell[a] = static_cast<std::int64_t>(std::floor(start[a] / g));
    const double d = ray.direction[a];
    step[a] = d > 0 ? 1 : -1;
    if (std::abs(d) < 1e-12) {
      next[a] = delta[a] = std::numeric_limits<double>::infinity();
      continue;
    }
    const double edge = (static_cast<double>(cell[a]) + (d > 0 ? 1 : 0)) * g;
    next[a] = t_start + (edge - start[a]) / d;
    delta[a] = g / std::abs(d);
  }
  const std::uint64_t seed = mix64(0xF011A6E5ULL + p.object);
  for (double t = t_start; t < t_end;) {
    const std::uint64_t h = lattice_hash(seed, cell[0], cell[1], cell[2]);
    if (unit_interval(h) < p.fill) {
      const std::uint64_t h1 = mix64(h + 1), h2 = mix64(h + 2);
      // Centre within 0.15 g of the cell centre, radius 0.2 .. 0.35 g: inside the cell.
      const Eigen::Vector3d centre(
          (static_cast<double>(cell[0]) + 0.5 + 0.3 * (unit_interval(h1) - 0.5)) * g,
          (static_cast<double>(cell[1]) + 0.5 + 0.3 * (unit_interval(h2) - 0.5)) * g,
          (static_cast<double>(cell[2]) + 0.5 + 0.3 * (unit_interval(mix64(h + 3)) - 0.5)) * g);
      const double radius = (0.2 + 0.15 * unit_interval(mix64(h + 4))) * g;
      if (inside_shape(p, centre, c, s)) {
        const Eigen::Vector3d o = ray.origin - centre;
        const double b = o.dot(ray.direction), q = o.squaredNorm() - radius * radius;
        const double disc = b * b - q;
        if (disc >= 0) {
          // Leaves are clipped to the shape: a sphere centred near its surface may stick out,
          // and counting that part would make a hit depend on where the walk starts.
          const double hit = -b - std::sqrt(disc);
          if (hit > t_min && hit >= t_near && hit < t_end) {
            return Intersection{hit, (o + hit * ray.direction) / radius};
          }
        }
      }
    }
    const int axis = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
    t = next[axis];
    next[axis] += delta[axis];
    cell[axis] += step[axis];
  }
  return std::nullopt;
}

}  // namespace

std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max) {
  return intersect(primitive, ray, t_min, t_max, std::cos(primitive.yaw), std::sin(primitive.yaw));
}

std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max, double cos_yaw, double sin_yaw) {
  if (primitive.grain > 0 && primitive.shape != Shape::kCylinder) {
    return intersect_scatter(primitive, ray, t_min, t_max, cos_yaw, sin_yaw);
  }
  switch (primitive.shape) {
    case Shape::kBox:
      return intersect_box(primitive, ray, t_min, t_max, cos_yaw, sin_yaw);
    case Shape::kCylinder:
      return intersect_cylinder(primitive, ray, t_min, t_max);
    case Shape::kEllipsoid:
      return intersect_ellipsoid(primitive, ray, t_min, t_max);
  }
  return std::nullopt;
}

void primitive_bounds(const Primitive& p, Eigen::Vector3d& low, Eigen::Vector3d& high) {
  Eigen::Vector3d extent = p.half;
  if (p.shape == Shape::kBox) {
    const double c = std::abs(std::cos(p.yaw)), s = std::abs(std::sin(p.yaw));
    extent.x() = c * p.half.x() + s * p.half.y();
    extent.y() = s * p.half.x() + c * p.half.y();
  } else if (p.shape == Shape::kCylinder) {
    extent.y() = p.half.x();
  }
  low = p.center - extent;
  high = p.center + extent;
}

}  // namespace lidarpr::sim
