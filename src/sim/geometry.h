#pragma once
/// \file
/// Analytic primitives of the simulated world and their exact ray intersections (no
/// triangle soups): yaw-oriented boxes, vertical cylinders and axis-aligned ellipsoids,
/// all in the world frame (x, y horizontal, z up, metres). A box or an ellipsoid can
/// instead be a volume of small scatterers (foliage: crowns, hedges, grass), which a ray
/// penetrates to a depth that varies from ray to ray, as LiDAR does vegetation.

#include <Eigen/Core>
#include <cstdint>
#include <optional>

namespace lidarpr::sim {

enum class Shape : std::uint8_t { kBox, kCylinder, kEllipsoid };

/// What a primitive represents; session changes act per category.
enum class Category : std::uint8_t {
  kBuilding,
  kTrunk,
  kCrown,
  kPole,
  kSign,
  kFence,
  kParked,   ///< Parked cars, forklifts, pallets: moved or removed between sessions
  kDynamic,  ///< Moving pedestrians and vehicles
  kRack,     ///< Warehouse shelving
  kWall,
  kColumn,
  kRoof,
  kFoliage,  ///< Hedges, bushes and grass verges (scatter volumes on the ground)
  kClutter,  ///< Kerbs, bins, bollards, bikes: small fixed street furniture
  kGarden,   ///< Raised front gardens: lawn on top, a retaining wall facing the street
};

/// One solid. Box: `half` = half extents in its own frame, rotated by `yaw` about z.
/// Cylinder: vertical axis through `center`, radius half.x(), half height half.z().
/// Ellipsoid: radii `half` along the world axes.
struct Primitive {
  Shape shape = Shape::kBox;
  Category category = Category::kBuilding;
  float reflectivity = 0.3f;  ///< Diffuse reflectivity [0, 1] (sets intensity)
  std::uint32_t object = 0;   ///< Parts of one object (trunk + crown) share this id
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Ones();
  double yaw = 0.0;  ///< [rad], boxes only
  /// > 0 makes a box or an ellipsoid a scatter volume: a world-aligned lattice of cells
  /// `grain` metres wide inside the shape, each holding with probability `fill` one sphere
  /// (a leaf cluster) whose place and size follow from the cell and `object` alone, so
  /// every session and every ray sees the same leaves. 0 = a solid.
  float grain = 0.0f;  ///< [m]
  float fill = 0.0f;   ///< [0, 1]
};

/// A ray `origin + t * direction`, direction of unit length, t in metres.
struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
};

struct Intersection {
  double t = 0.0;          ///< Distance along the ray [m]
  Eigen::Vector3d normal;  ///< Unit surface normal at the hit (world frame)
};

/// The first intersection with t in (t_min, t_max), if any. A ray starting inside a
/// solid hits its far side.
std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max);

/// As above with the box's cos(yaw), sin(yaw) precomputed (ignored for other shapes).
std::optional<Intersection> intersect(const Primitive& primitive, const Ray& ray, double t_min,
                                      double t_max, double cos_yaw, double sin_yaw);

/// Axis-aligned bounds of a primitive [m].
void primitive_bounds(const Primitive& primitive, Eigen::Vector3d& low, Eigen::Vector3d& high);

}  // namespace lidarpr::sim
