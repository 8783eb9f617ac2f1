#include "experiment/loop_graph.h"

#include <chrono>

#include "posegraph/information.h"
#include "posegraph/pose_graph.h"

namespace lidarpr::experiment {

LoopGraph::LoopGraph(const posegraph::PoseGraphSettings& settings)
    : settings_(settings), graph_(std::make_unique<posegraph::PoseGraph>(settings.solver)) {}

LoopGraph::~LoopGraph() = default;

void LoopGraph::add_scan(const Eigen::Isometry3d& T_world_estimate) {
  const Eigen::Isometry3d placed = predict(T_world_estimate);
  const std::int64_t id = graph_->add_node(placed);
  if (id > 0) {
    const Eigen::Isometry3d step = last_estimate_.inverse() * T_world_estimate;
    graph_->add_odometry_edge(id - 1, id, step,
                              posegraph::odometry_information(step, settings_.odometry));
  }
  last_estimate_ = T_world_estimate;
}

Eigen::Isometry3d LoopGraph::predict(const Eigen::Isometry3d& T_world_estimate) const {
  if (graph_->size() == 0) return T_world_estimate;
  // The odometry's step, chained onto the latest node as optimised: after a closure the
  // scans that follow start from the corrected pose, not from where the drift put them.
  Eigen::Isometry3d placed = graph_->pose(static_cast<std::int64_t>(graph_->size()) - 1) *
                             (last_estimate_.inverse() * T_world_estimate);
  placed.linear() = Eigen::Quaterniond(placed.rotation()).normalized().toRotationMatrix();
  return placed;
}

std::size_t LoopGraph::size() const {
  return graph_->size();
}

LoopGraphOptimization LoopGraph::add_closure(std::int64_t candidate_node, std::int64_t query_node,
                                             const Eigen::Isometry3d& T_candidate_query,
                                             double fitness_m2, bool injected) {
  graph_->add_loop_edge(candidate_node, query_node, T_candidate_query,
                        posegraph::closure_information(fitness_m2, settings_.closure));
  closures_.push_back({candidate_node, query_node, T_candidate_query, injected});
  const auto start = std::chrono::steady_clock::now();
  const auto report = graph_->optimize();
  LoopGraphOptimization out;
  out.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  out.iterations = report.iterations;
  out.converged = report.converged;
  return out;
}

std::vector<Eigen::Isometry3d> LoopGraph::poses() const {
  return graph_->poses();
}

std::vector<double> LoopGraph::closure_errors() const {
  return graph_->loop_edge_errors();
}

void LoopGraph::save(const std::filesystem::path& dir) const {
  graph_->save(dir);
}

}  // namespace lidarpr::experiment
