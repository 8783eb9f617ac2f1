#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/rng.h"
#include "sim/surface.h"

namespace lidarpr::sim {

void GroundStyle::build_field() {
  if (road.points().empty()) return;
  auto f = std::make_shared<RoadField>();
  Eigen::Vector2d low = road.points()[0], high = low;
  for (const auto& p : road.points()) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  f->origin = low - Eigen::Vector2d(12, 12);
  f->width = static_cast<int>((high.x() - low.x() + 24) / RoadField::kStep) + 2;
  f->height = static_cast<int>((high.y() - low.y() + 24) / RoadField::kStep) + 2;
  const auto nodes = static_cast<std::size_t>(f->width) * static_cast<std::size_t>(f->height);
  f->lateral.assign(nodes, NAN);
  f->s.assign(nodes, NAN);
  for (int y = 0; y < f->height; ++y) {
    for (int x = 0; x < f->width; ++x) {
      const auto near = road.nearest(f->origin + RoadField::kStep * Eigen::Vector2d(x, y), 10.0);
      if (!std::isfinite(near.distance)) continue;
      const auto i = static_cast<std::size_t>(y) * static_cast<std::size_t>(f->width) +
                     static_cast<std::size_t>(x);
      f->lateral[i] = static_cast<float>(near.lateral);
      f->s[i] = static_cast<float>(near.s);
    }
  }
  field = std::move(f);
}

World::World(Terrain terrain, GroundStyle ground, std::vector<Primitive> primitives)
    : terrain_(std::move(terrain)), ground_(std::move(ground)), primitives_(std::move(primitives)) {
  if (!ground_.field) ground_.build_field();
  for (const auto& p : primitives_) {
    yaw_cos_sin_.emplace_back(std::cos(p.yaw), std::sin(p.yaw));
    roughness_.push_back(category_roughness(p.category));
  }
  if (primitives_.empty()) return;
  Eigen::Vector3d low, high, all_low = Eigen::Vector3d::Constant(INFINITY),
                             all_high = Eigen::Vector3d::Constant(-INFINITY);
  for (const auto& p : primitives_) {
    primitive_bounds(p, low, high);
    all_low = all_low.cwiseMin(low);
    all_high = all_high.cwiseMax(high);
  }
  origin_ = all_low.head<2>() - Eigen::Vector2d(1, 1);
  width_ = static_cast<int>((all_high.x() - origin_.x()) / kCell) + 2;
  height_ = static_cast<int>((all_high.y() - origin_.y()) / kCell) + 2;
  const std::size_t cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  std::vector<std::uint32_t> counts(cells + 1, 0);
  cell_top_.assign(cells, -std::numeric_limits<float>::infinity());
  auto for_cells = [&](const Primitive& p, auto&& visit) {
    Eigen::Vector3d lo, hi;
    primitive_bounds(p, lo, hi);
    const int x0 = static_cast<int>((lo.x() - origin_.x()) / kCell);
    const int x1 = static_cast<int>((hi.x() - origin_.x()) / kCell);
    const int y0 = static_cast<int>((lo.y() - origin_.y()) / kCell);
    const int y1 = static_cast<int>((hi.y() - origin_.y()) / kCell);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) visit(static_cast<std::size_t>(y * width_ + x), hi.z());
    }
  };
  for (const auto& p : primitives_) for_cells(p, [&](std::size_t c, double) { ++counts[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  cell_start_ = counts;
  cell_items_.resize(counts.back());
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (std::uint32_t i = 0; i < primitives_.size(); ++i) {
    for_cells(primitives_[i], [&](std::size_t c, double top) {
      cell_items_[fill[c]++] = i;
      cell_top_[c] = std::max(cell_top_[c], static_cast<float>(top));
    });
  }
}

Path::Nearest World::road_offset(double x, double y) const {
  Path::Nearest near;
  if (ground_.field) {
    const auto& f = *ground_.field;
    const double gx = (x - f.origin.x()) / f.kStep, gy = (y - f.origin.y()) / f.kStep;
    const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
    if (ix >= 0 && iy >= 0 && ix + 1 < f.width && iy + 1 < f.height) {
      const double fx = gx - ix, fy = gy - iy;
      const auto i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(f.width) +
                     static_cast<std::size_t>(ix);
      const std::size_t w = static_cast<std::size_t>(f.width);
      const double l = (1 - fy) * ((1 - fx) * f.lateral[i] + fx * f.lateral[i + 1]) +
                       fy * ((1 - fx) * f.lateral[i + w] + fx * f.lateral[i + w + 1]);
      const double s = (1 - fy) * ((1 - fx) * f.s[i] + fx * f.s[i + 1]) +
                       fy * ((1 - fx) * f.s[i + w] + fx * f.s[i + w + 1]);
      if (std::isfinite(l)) near = Path::Nearest{std::abs(l), s, l};  // NaN when a node is far
    }
  } else {
    near = ground_.road.nearest(Eigen::Vector2d(x, y), ground_.road_half_width + 4.0);
  }
  return near;
}

World::GroundSurface World::ground_surface(double x, double y) const {
  if (ground_.road.points().empty()) return {ground_.indoor ? 0.3f : 0.4f, 0.03f};
  const double half = ground_.road_half_width;
  const Path::Nearest near = road_offset(x, y);
  if (ground_.indoor) {
    // Polished concrete with painted aisle lines.
    return {std::abs(near.distance - half) < 0.06 ? 0.75f : 0.3f, 0.005f};
  }
  if (near.distance < half) {
    const bool centre_dash = std::abs(near.lateral) < 0.08 && std::fmod(near.s, 9.0) < 3.0;
    const bool edge_line = std::abs(near.distance - (half - 0.3)) < 0.08;
    return {centre_dash || edge_line ? 0.7f : 0.1f, 0.005f};  // paint, asphalt
  }
  if (near.distance < half + 3.0) return {0.32f, 0.012f};  // paving slabs
  // Grass and soil: reflectivity varies patch by patch (2 m cells), fixed by position.
  const auto cx = static_cast<std::int64_t>(std::floor(x / 2.0));
  const auto cy = static_cast<std::int64_t>(std::floor(y / 2.0));
  const std::uint64_t h = mix64(static_cast<std::uint64_t>(cx) * 0x9E3779B97F4A7C15ULL ^
                                static_cast<std::uint64_t>(cy));
  return {0.25f + 0.15f * static_cast<float>(h >> 40) / static_cast<float>(1 << 24), 0.04f};
}

float World::ground_reflectivity(double x, double y) const {
  return ground_surface(x, y).reflectivity;
}

std::optional<Hit> World::cast(const Ray& ray, double t_max,
                               const std::vector<Primitive>* extra) const {
  std::optional<Hit> best;
  double best_t = t_max;
  if (auto ground = terrain_.intersect(ray, best_t)) {
    best_t = ground->t;
    const Eigen::Vector3d p = ray.origin + ground->t * ray.direction;
    const GroundSurface surface = ground_surface(p.x(), p.y());
    best = Hit{ground->t, ground->normal, surface.reflectivity, surface.roughness, kGround};
  }
  if (extra != nullptr) {
    for (std::size_t i = 0; i < extra->size(); ++i) {
      if (auto hit = intersect((*extra)[i], ray, 1e-6, best_t)) {
        best_t = hit->t;
        best = Hit{hit->t, hit->normal, (*extra)[i].reflectivity,
                   category_roughness((*extra)[i].category), -2 - static_cast<std::int32_t>(i)};
      }
    }
  }
  auto test = [&](std::uint32_t index) {
    const Primitive& primitive = primitives_[index];
    const Eigen::Vector2d& cs = yaw_cos_sin_[index];
    if (auto hit = intersect(primitive, ray, 1e-6, best_t, cs.x(), cs.y())) {
      best_t = hit->t;
      best = Hit{hit->t, hit->normal, primitive.reflectivity, roughness_[index],
                 static_cast<std::int32_t>(index)};
    }
  };
  if (primitives_.empty()) return best;

  // Clip the ray's xy projection to the grid rectangle.
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.direction;
  const double grid_low[2] = {origin_.x(), origin_.y()};
  const double grid_high[2] = {origin_.x() + width_ * kCell, origin_.y() + height_ * kCell};
  double t0 = 0, t1 = best_t;
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < grid_low[a] || o[a] >= grid_high[a]) return best;
      continue;
    }
    double ta = (grid_low[a] - o[a]) / d[a], tb = (grid_high[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return best;

  const Eigen::Vector3d start = o + t0 * d;
  int cx = std::clamp(static_cast<int>((start.x() - origin_.x()) / kCell), 0, width_ - 1);
  int cy = std::clamp(static_cast<int>((start.y() - origin_.y()) / kCell), 0, height_ - 1);
  const int step_x = d.x() > 0 ? 1 : -1, step_y = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  auto boundary_t = [&](int cell, int step, int axis) {
    if (std::abs(d[axis]) < 1e-12) return inf;
    const double edge =
        (axis == 0 ? origin_.x() : origin_.y()) + (cell + (step > 0 ? 1 : 0)) * kCell;
    return (edge - o[axis]) / d[axis];
  };
  double next_x = boundary_t(cx, step_x, 0), next_y = boundary_t(cy, step_y, 1);
  const double delta_x = std::abs(d.x()) < 1e-12 ? inf : kCell / std::abs(d.x());
  const double delta_y = std::abs(d.y()) < 1e-12 ? inf : kCell / std::abs(d.y());
  double t_cell = t0;
  while (t_cell < best_t) {
    const double t_exit = std::min({next_x, next_y, t1});
    const std::size_t cell = static_cast<std::size_t>(cy * width_ + cx);
    // z is monotonic along the ray: the segment's lowest point is at one of its ends.
    const double z_low = std::min(o.z() + t_cell * d.z(), o.z() + std::min(t_exit, best_t) * d.z());
    if (z_low <= cell_top_[cell]) {
      for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        test(cell_items_[k]);
      }
    }
    if (t_exit >= t1) break;
    if (next_x < next_y) {
      cx += step_x;
      t_cell = next_x;
      next_x += delta_x;
      if (cx < 0 || cx >= width_) break;
    } else {
      cy += step_y;
      t_cell = next_y;
      next_y += delta_y;
      if (cy < 0 || cy >= height_) break;
    }
  }
  return best;
}

}  // namespace lidarpr::sim
