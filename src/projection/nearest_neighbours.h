#pragma once
/// \file
/// Exact k nearest neighbours of every point of a cloud among the cloud's own points, the
/// point itself included: the neighbourhoods of the exact curvature (paper, Methods).
///
/// All queries are the cloud's points, so they are answered a leaf at a time rather than a
/// point at a time: a KD-tree with leaves of 32-63 points (median splits on the widest
/// axis); for every leaf, the leaves that can hold a neighbour of any of its points are
/// found once (within the diagonal of the smallest node around it holding k points) and
/// sorted by distance; each point then scans those that its own bound reaches, starting
/// from the bound its predecessor's k-th distance gives (triangle inequality) and
/// tightening it as it goes. No approximation: a leaf is skipped only when its box lies
/// beyond the point's current k-th distance. Distances are computed in float as nanoflann's
/// L2_Simple_Adaptor computes them (dx * dx + dy * dy + dz * dz); among equal distances at the k-th
/// place, the point earlier in the tree's order is kept.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "data/scan.h"

namespace lidarpr::projection {

/// One point's k nearest neighbours (min(k, cloud size) of them, in no particular order;
/// the point itself among them unless more than k points share its position): indices
/// into the cloud and their coordinates, side by side.
/// Valid during the visitor's call only.
struct Neighbourhood {
  const std::uint32_t* index = nullptr;
  const float* x = nullptr;
  const float* y = nullptr;
  const float* z = nullptr;
  std::size_t count = 0;
};

/// Called once per point; `point` indexes the cloud.
using NeighbourhoodVisitor = std::function<void(std::size_t point, const Neighbourhood&)>;

/// Visits the k nearest neighbours of every point, in the tree's order of the points (not
/// index order). Throws lidarpr::Error for k < 1 or more than 2^32 - 1 points; an empty
/// cloud visits nothing.
void for_each_k_nearest(const std::vector<data::Point>& points, std::size_t k,
                        const NeighbourhoodVisitor& visit);

}  // namespace lidarpr::projection
