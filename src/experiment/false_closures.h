#pragma once
/// \file
/// False loop closures injected into a replay's pose graph (pose_graph.inject_false_closures):
/// the robust loss must keep them from bending the trajectory (docs/loop.md).

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/rng.h"

namespace lidarpr::experiment {

class LoopGraph;

/// Scans of a replay of `scans` at which a false closure is injected, in order: `count`
/// draws from the second half, where places 50 m back exist; none for fewer than 4 scans.
std::vector<std::size_t> injection_scans(std::size_t scans, int count, Rng rng);

/// Adds a false closure (identity relative pose) to node `query_node` from a random earlier
/// node at least 50 m away by the ground truth, or the farthest when none is; false when
/// there is no earlier node. Nodes are map entries: the replay's scans from `first_node` on,
/// whose true positions `node_truth` holds. The optimisation's time is added to
/// `optimize_ms`.
bool inject_false_closure(LoopGraph& graph, const std::vector<Eigen::Vector3d>& node_truth,
                          std::int64_t first_node, std::int64_t query_node, Rng& rng,
                          double& optimize_ms);

}  // namespace lidarpr::experiment
