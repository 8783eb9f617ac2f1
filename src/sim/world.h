#pragma once
/// \file
/// A simulated world: terrain, road markings and primitives, with a uniform 2-D grid over
/// the primitives (cell lists + per-cell top height) that a ray walks cell by cell
/// (Amanatides-Woo), stopping once the next cell starts beyond the closest hit.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "sim/geometry.h"
#include "sim/path.h"
#include "sim/terrain.h"

namespace lidarpr::sim {

/// How the ground is painted (its reflectivity): road with lane markings, sidewalk and
/// grass outdoors; concrete with aisle lines indoors.
struct GroundStyle {
  bool indoor = false;
  double road_half_width = 3.5;  ///< [m]
  Path road;                     ///< Centre line; empty = uniform ground

  /// Signed lateral offset and arc length of the nearest road point, sampled every
  /// kStep metres (bilinear between nodes): ground paint needs them for every ground
  /// return, and a raster lookup is ~20x cheaper than a nearest-segment search.
  struct RoadField {
    static constexpr double kStep = 0.5;  ///< [m]
    Eigen::Vector2d origin = Eigen::Vector2d::Zero();
    int width = 0, height = 0;
    std::vector<float> lateral, s;  ///< NaN beyond 10 m from the road
  };
  std::shared_ptr<const RoadField> field;

  /// Builds `field` from `road` (no-op for an empty road).
  void build_field();
};

/// Closest hit of a ray.
struct Hit {
  double t = 0;            ///< Range along the ray [m]
  Eigen::Vector3d normal;  ///< Unit surface normal (world)
  float reflectivity = 0;
  float roughness = 0;          ///< Relief amplitude of the surface hit [m] (sim/surface.h)
  std::int32_t primitive = -1;  ///< Index into primitives(), kGround, or kExtra - i for extras
};

class World {
 public:
  static constexpr std::int32_t kGround = -1;
  static constexpr double kCell = 4.0;  ///< Grid cell size [m]

  World(Terrain terrain, GroundStyle ground, std::vector<Primitive> primitives);

  /// Closest hit with t < t_max among the terrain, the primitives and `extra` (a few
  /// moving objects, tested one by one; an extra i is reported as primitive -2 - i).
  std::optional<Hit> cast(const Ray& ray, double t_max,
                          const std::vector<Primitive>* extra = nullptr) const;

  const Terrain& terrain() const { return terrain_; }
  const GroundStyle& ground() const { return ground_; }
  const std::vector<Primitive>& primitives() const { return primitives_; }
  struct GroundSurface {
    float reflectivity = 0;
    float roughness = 0;  ///< Relief amplitude [m]: smooth asphalt, paving, rough grass
  };
  /// What the ground is at (x, y): road (asphalt, paint), sidewalk, grass; concrete indoors.
  GroundSurface ground_surface(double x, double y) const;
  /// ground_surface(x, y).reflectivity.
  float ground_reflectivity(double x, double y) const;

 private:
  /// Nearest road point from the raster of GroundStyle::field (a search without it).
  Path::Nearest road_offset(double x, double y) const;

  Terrain terrain_;
  GroundStyle ground_;
  std::vector<Primitive> primitives_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int width_ = 0, height_ = 0;
  std::vector<std::uint32_t> cell_start_, cell_items_;
  std::vector<float> cell_top_;               // highest z of any primitive in the cell
  std::vector<Eigen::Vector2d> yaw_cos_sin_;  // per primitive, saves a sincos per box test
  std::vector<float> roughness_;              // per primitive, from its category
};

}  // namespace lidarpr::sim
