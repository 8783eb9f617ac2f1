#pragma once
/// \file
/// The pose graph of a replay (`lidarpr loop --optimize`): a node per replayed scan at its
/// pose estimate, an odometry edge between consecutive estimates weighed by the odometry
/// noise model, a loop edge per verified closure weighed by its fit, optimised after each
/// closure as a robot's process would, within the solver's budget. A prior map (a map saved
/// in an earlier session) joins as fixed nodes before the first scan, its entries' ids the
/// node ids, so closures to it anchor the new session; the session's first node is held
/// until the first such closure frees it. Ceres builds it; a build
/// without Ceres has the class and refuses to construct it, naming the option.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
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

  /// Nodes 0 .. poses.size() - 1, held fixed: a prior map's entries at their poses (an entry
  /// without a pose: no node a closure may name). Only before the first scan.
  void add_prior(const std::vector<std::optional<Eigen::Isometry3d>>& poses);
  std::size_t prior_size() const { return prior_has_pose_.size(); }
  /// A closure may name `node`: a scan's, or a prior entry's with a pose.
  bool can_close_with(std::int64_t node) const;
  /// Moves the session's nodes (every node after the prior map's) by T_map_session: its frame
  /// located in the prior map's (a relocalisation). The odometry keeps its own frame.
  void rebase(const Eigen::Isometry3d& T_map_session);

  /// The next scan's node, with the odometry edge from the one before: placed by the
  /// odometry's step from the latest node's current (optimised) pose.
  void add_scan(const Eigen::Isometry3d& T_world_estimate);
  /// Where add_scan() would place a scan whose odometry estimate is `T_world_estimate`: the
  /// back end's current estimate of it, what a SLAM system hands its place recognizer.
  Eigen::Isometry3d predict(const Eigen::Isometry3d& T_world_estimate) const;
  /// The odometry's frame in the graph's at the latest node (predict(T) = this * T): how far
  /// the closures so far moved the odometry.
  Eigen::Isometry3d T_graph_odometry() const;
  std::size_t size() const;

  /// A loop edge measuring the query's pose in the candidate's frame, weighed by the fit;
  /// then an optimisation. Throws lidarpr::Error for a node a closure may not name.
  LoopGraphOptimization add_closure(std::int64_t candidate_node, std::int64_t query_node,
                                    const Eigen::Isometry3d& T_candidate_query, double fitness_m2,
                                    bool injected = false);

  /// The current estimates of every node: what the graph made of the odometry, corrected by
  /// the closures so far (the prior map's first).
  std::vector<Eigen::Isometry3d> poses() const;
  /// The same for the scans' nodes only (after the prior map's).
  std::vector<Eigen::Isometry3d> scan_poses() const;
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
  std::vector<bool> prior_has_pose_;  ///< Per prior node
  bool session_held_ = false;         ///< The session's first node is fixed (no prior closure yet)
};

}  // namespace lidarpr::experiment
