#include "experiment/loop_graph.h"

#include <fmt/format.h>

#include <chrono>

#include "core/elapsed.h"
#include "core/error.h"
#include "posegraph/information.h"
#include "posegraph/pose_graph.h"

namespace lidarpr::experiment {

LoopGraph::LoopGraph(const posegraph::PoseGraphSettings& settings)
    : settings_(settings), graph_(std::make_unique<posegraph::PoseGraph>(settings.solver)) {}

LoopGraph::~LoopGraph() = default;

void LoopGraph::add_prior(const std::vector<std::optional<Eigen::Isometry3d>>& poses) {
  if (graph_->size() > prior_size()) {
    fail("a prior map joins the pose graph before the first scan ({} scans in it)",
         graph_->size() - prior_size());
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    with_context(fmt::format("prior map entry {}", prior_size()), [&] {
      graph_->add_node(poses[i].value_or(Eigen::Isometry3d::Identity()), /*fixed=*/true);
    });
    prior_has_pose_.push_back(poses[i].has_value());
  }
}

bool LoopGraph::can_close_with(std::int64_t node) const {
  if (node < 0 || static_cast<std::size_t>(node) >= graph_->size()) return false;
  return static_cast<std::size_t>(node) >= prior_size() ||
         prior_has_pose_[static_cast<std::size_t>(node)];
}

void LoopGraph::rebase(const Eigen::Isometry3d& T_map_session) {
  if (graph_->size() == prior_size()) {
    fail("rebase: the pose graph holds no scan of the session yet");
  }
  graph_->transform_nodes(static_cast<std::int64_t>(prior_size()), T_map_session);
}

void LoopGraph::add_scan(const Eigen::Isometry3d& T_world_estimate) {
  const bool first = graph_->size() == prior_size();
  const Eigen::Isometry3d placed = first ? T_world_estimate : predict(T_world_estimate);
  // The session's first node holds its chain until a closure ties it to the prior map.
  const std::int64_t id = graph_->add_node(placed, /*fixed=*/first && prior_size() > 0);
  session_held_ = session_held_ || (first && prior_size() > 0);
  if (!first) {
    const Eigen::Isometry3d step = last_estimate_.inverse() * T_world_estimate;
    graph_->add_odometry_edge(id - 1, id, step,
                              posegraph::odometry_information(step, settings_.odometry));
  }
  last_estimate_ = T_world_estimate;
}

Eigen::Isometry3d LoopGraph::T_graph_odometry() const {
  if (graph_->size() == prior_size()) return Eigen::Isometry3d::Identity();
  // The latest node as optimised against the odometry's estimate of it: after a closure the
  // scans that follow start from the corrected pose, not from where the drift put them.
  Eigen::Isometry3d T =
      graph_->pose(static_cast<std::int64_t>(graph_->size()) - 1) * last_estimate_.inverse();
  T.linear() = Eigen::Quaterniond(T.rotation()).normalized().toRotationMatrix();
  return T;
}

Eigen::Isometry3d LoopGraph::predict(const Eigen::Isometry3d& T_world_estimate) const {
  Eigen::Isometry3d placed = T_graph_odometry() * T_world_estimate;
  placed.linear() = Eigen::Quaterniond(placed.rotation()).normalized().toRotationMatrix();
  return placed;
}

std::size_t LoopGraph::size() const {
  return graph_->size();
}

LoopGraphOptimization LoopGraph::add_closure(std::int64_t candidate_node, std::int64_t query_node,
                                             const Eigen::Isometry3d& T_candidate_query,
                                             double fitness_m2, bool injected) {
  for (const std::int64_t node : {candidate_node, query_node}) {
    if (!can_close_with(node)) {
      fail("a closure names node {}: {}", node,
           node >= 0 && static_cast<std::size_t>(node) < prior_size()
               ? "a prior map entry without a pose"
               : fmt::format("the graph holds nodes 0 to {}", graph_->size() - 1));
    }
  }
  if (session_held_ &&
      std::min(candidate_node, query_node) < static_cast<std::int64_t>(prior_size())) {
    graph_->set_fixed(static_cast<std::int64_t>(prior_size()),
                      false);  // the prior map anchors it now
    session_held_ = false;
  }
  graph_->add_loop_edge(candidate_node, query_node, T_candidate_query,
                        posegraph::closure_information(fitness_m2, settings_.closure));
  closures_.push_back({candidate_node, query_node, T_candidate_query, injected});
  const auto start = std::chrono::steady_clock::now();
  const auto report = graph_->optimize();
  LoopGraphOptimization out;
  out.time_ms = milliseconds_since(start);
  out.iterations = report.iterations;
  out.converged = report.converged;
  return out;
}

std::vector<Eigen::Isometry3d> LoopGraph::poses() const {
  return graph_->poses();
}

std::vector<Eigen::Isometry3d> LoopGraph::scan_poses() const {
  auto all = graph_->poses();
  all.erase(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(prior_size()));
  return all;
}

std::vector<double> LoopGraph::closure_errors() const {
  return graph_->loop_edge_errors();
}

void LoopGraph::save(const std::filesystem::path& dir) const {
  graph_->save(dir);
}

}  // namespace lidarpr::experiment
