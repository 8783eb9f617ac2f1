#include "sim/geometry.h"

#include <cmath>
#include <limits>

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

}  // namespace

std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max) {
  return intersect(primitive, ray, t_min, t_max, std::cos(primitive.yaw), std::sin(primitive.yaw));
}

std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max, double cos_yaw, double sin_yaw) {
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
