#pragma once
/// \file
/// The surface detail analytic primitives lack, fixed by position so that every session
/// and every ray sees the same surface: relief (a return moves along its ray by the height
/// of a smooth noise field over the surface) and reflectivity texture (stains, joints,
/// weathering). Per-return speckle is drawn by the LiDAR simulator.

#include <Eigen/Core>
#include <cstdint>

#include "sim/geometry.h"

namespace lidarpr::sim {

/// A hash of lattice point (x, y, z) under `seed`: what fixes a leaf or a noise value by
/// position alone.
std::uint64_t lattice_hash(std::uint64_t seed, std::int64_t x, std::int64_t y, std::int64_t z);

/// Smooth value noise in [-1, 1]: trilinear interpolation, with a smoothstep fade, of
/// random values at the corners of a cubic lattice of spacing `scale` metres; the values
/// follow from the lattice point and `seed` alone.
double value_noise(const Eigen::Vector3d& position, double scale, std::uint64_t seed);

/// Relief amplitude of a category's surfaces [m] (0: perfectly smooth, e.g. painted metal).
float category_roughness(Category category);

/// Where a return lands once relief is applied: `range` moved by roughness * noise along
/// the ray, divided by the incidence cosine (a bump of height h along the normal is h /
/// cos further along the ray), with the cosine floored at 0.3 so grazing rays do not jump.
double rough_range(const Eigen::Vector3d& hit, double range, double cos_incidence, float roughness);

/// Reflectivity with texture: multiplied by 1 + 0.15 * noise at 0.4 m scale (different
/// field from the relief), clamped to [0, 1].
float textured_reflectivity(const Eigen::Vector3d& hit, float reflectivity);

}  // namespace lidarpr::sim
