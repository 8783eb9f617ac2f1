#include "experiment/false_closures.h"

#include <algorithm>

#include "experiment/loop_graph.h"

namespace lidarpr::experiment {

std::vector<std::size_t> injection_scans(std::size_t scans, int count, Rng rng) {
  std::vector<std::size_t> out;
  if (count <= 0 || scans < 4) return out;
  for (int i = 0; i < count; ++i) {
    out.push_back(scans / 2 + static_cast<std::size_t>(rng.uniform_index(scans - scans / 2)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool inject_false_closure(LoopGraph& graph, const std::vector<Eigen::Vector3d>& node_truth,
                          std::int64_t first_node, std::int64_t query_node, Rng& rng,
                          double& optimize_ms) {
  constexpr double kFalseClosureDistance = 50.0;
  const auto at = [&](std::int64_t node) {
    return node_truth[static_cast<std::size_t>(node - first_node)];
  };
  std::vector<std::int64_t> far;
  for (std::int64_t j = first_node; j < query_node; ++j) {
    if ((at(j) - at(query_node)).norm() > kFalseClosureDistance) far.push_back(j);
  }
  std::int64_t pick = -1;
  if (!far.empty()) {
    pick = far[static_cast<std::size_t>(rng.uniform_index(far.size()))];
  } else {  // a small world: the farthest scan
    double farthest = 0;
    for (std::int64_t j = first_node; j < query_node; ++j) {
      const double d = (at(j) - at(query_node)).norm();
      if (d > farthest) farthest = d, pick = j;
    }
  }
  if (pick < 0) return false;
  optimize_ms +=
      graph.add_closure(pick, query_node, Eigen::Isometry3d::Identity(), 0.0, true).time_ms;
  return true;
}

}  // namespace lidarpr::experiment
