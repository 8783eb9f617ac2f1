#pragma once
/// \file
/// The pose graph of a replay (`lidarpr loop --optimize`): a node per replayed scan at its
/// pose estimate, an odometry edge between consecutive estimates weighed by the odometry
/// noise model, a loop edge per verified closure weighed by its fit, optimised after each
/// closure as a robot's process would, within the solver's budget. Ceres builds it; a build
/// without Ceres has the class and refuses to construct it, naming the option.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "posegraph/pose_graph_config.h"

namespace lidarpr::posegraph {
class PoseGraph;
}

namespace lidarpr::experiment {

/// One loop edge of the graph, as the replay reports it.
struct LoopGraphClosure {
  std::int64_t candidate_node = 0, query_node = 0;
  Eigen::Isometry3d T_candidate_query = Eigen::Isometry3d::Identity();  ///< As measured
  bool injected = false;  ///< Added on purpose (pose_graph.inject_false_closures)
};

/// One optimisation after a closure.
struct LoopGraphOptimization {
  double time_ms = 0;  ///< Wall time of the solve and of reading the poses back
  int iterations = 0;
  bool converged = false;
};

class LoopGraph {
 public:
  /// Throws lidarpr::Error in a build without Ceres (LIDARPR_WITH_CERES=OFF), and for bad
  /// settings.
  explicit LoopGraph(const posegraph::PoseGraphSettings& settings);
  ~LoopGraph();
  LoopGraph(const LoopGraph&) = delete;
  LoopGraph& operator=(const LoopGraph&) = delete;

  /// The next scan's node, with the odometry edge from the one before: placed by the
  /// odometry's step from the latest node's current (optimised) pose.
  void add_scan(const Eigen::Isometry3d& T_world_estimate);
  /// Where add_scan() would place a scan whose odometry estimate is `T_world_estimate`: the
  /// back end's current estimate of it, what a SLAM system hands its place recognizer.
  Eigen::Isometry3d predict(const Eigen::Isometry3d& T_world_estimate) const;
  std::size_t size() const;

  /// A loop edge measuring the query's pose in the candidate's frame, weighed by the fit;
  /// then an optimisation.
  LoopGraphOptimization add_closure(std::int64_t candidate_node, std::int64_t query_node,
                                    const Eigen::Isometry3d& T_candidate_query, double fitness_m2,
                                    bool injected = false);

  /// The current estimates of every node: what the graph made of the odometry, corrected by
  /// the closures so far.
  std::vector<Eigen::Isometry3d> poses() const;
  const std::vector<LoopGraphClosure>& closures() const { return closures_; }
  /// The whitened error of every closure at the current poses, in closures() order.
  std::vector<double> closure_errors() const;
  /// Writes the graph (posegraph::PoseGraph::save) into `dir`.
  void save(const std::filesystem::path& dir) const;
  /// The loss scale: a closure whose error is beyond it pulls with less than full force.
  double loss_scale() const { return settings_.solver.loop_loss_scale; }

 private:
  posegraph::PoseGraphSettings settings_;
  std::unique_ptr<posegraph::PoseGraph> graph_;
  std::vector<LoopGraphClosure> closures_;
  Eigen::Isometry3d last_estimate_ = Eigen::Isometry3d::Identity();
};

}  // namespace lidarpr::experiment
