#include "sim/surface.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"

namespace lidarpr::sim {
namespace {

constexpr std::uint64_t kReliefSeed = 0x5E11EF0000000001ULL;
constexpr std::uint64_t kTextureSeed = 0x7E37E50000000002ULL;
constexpr double kReliefScale = 0.3;   // [m] bumps about as wide as a KITTI beam gap at 10 m
constexpr double kTextureScale = 0.4;  // [m]

double lattice_value(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  return 2.0 * unit_interval(lattice_hash(seed, x, y, z)) - 1.0;
}

double fade(double t) {
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

std::uint64_t lattice_hash(std::uint64_t seed, std::int64_t x, std::int64_t y, std::int64_t z) {
  std::uint64_t h = mix64(seed ^ static_cast<std::uint64_t>(x));
  h = mix64(h ^ static_cast<std::uint64_t>(y));
  return mix64(h ^ static_cast<std::uint64_t>(z));
}

double value_noise(const Eigen::Vector3d& position, double scale, std::uint64_t seed) {
  const Eigen::Vector3d q = position / scale;
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto x = static_cast<std::int64_t>(fx), y = static_cast<std::int64_t>(fy),
             z = static_cast<std::int64_t>(fz);
  const double u = fade(q.x() - fx), v = fade(q.y() - fy), w = fade(q.z() - fz);
  double value = 0;
  for (int dz = 0; dz <= 1; ++dz) {
    for (int dy = 0; dy <= 1; ++dy) {
      for (int dx = 0; dx <= 1; ++dx) {
        const double weight = (dx ? u : 1 - u) * (dy ? v : 1 - v) * (dz ? w : 1 - w);
        value += weight * lattice_value(x + dx, y + dy, z + dz, seed);
      }
    }
  }
  return value;
}

float category_roughness(Category category) {
  switch (category) {
    case Category::kBuilding:  // plaster, brick, window recesses
    case Category::kWall:
      return 0.03f;
    case Category::kTrunk:  // bark
      return 0.03f;
    case Category::kFence:  // slats, mesh, posts
      return 0.04f;
    case Category::kGarden:  // lawn tufts, soil, flower beds
      return 0.07f;
    case Category::kClutter:
      return 0.02f;
    case Category::kParked:  // body panels, wheels, mirrors
    case Category::kDynamic:
      return 0.02f;
    case Category::kRoof:
    case Category::kColumn:
    case Category::kRack:
      return 0.01f;
    case Category::kPole:
    case Category::kSign:
    case Category::kCrown:  // scatter volumes carry their own relief
    case Category::kFoliage:
      return 0.0f;
  }
  return 0.0f;
}

double rough_range(const Eigen::Vector3d& hit, double range, double cos_incidence,
                   float roughness) {
  if (roughness <= 0) return range;
  const double relief = roughness * value_noise(hit, kReliefScale, kReliefSeed);
  return range + relief / std::max(std::abs(cos_incidence), 0.3);
}

float textured_reflectivity(const Eigen::Vector3d& hit, float reflectivity) {
  const double texture = 1.0 + 0.15 * value_noise(hit, kTextureScale, kTextureSeed);
  return static_cast<float>(std::clamp(reflectivity * texture, 0.0, 1.0));
}

}  // namespace lidarpr::sim
