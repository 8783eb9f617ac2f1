#pragma once
/// \file
/// A pose graph for loop closure: SE(3) poses of the nodes (T_world_node), odometry edges
/// between consecutive pose estimates and loop edges from verified closures, each a measured
/// relative pose T_from_to with a 6x6 information matrix, optimised with Ceres
/// (Levenberg-Marquardt, sparse Cholesky).
///
/// The error of an edge (from a, to b, measurement T_ab) at poses T_wa, T_wb is
///   e = [ t(T_ab^-1 T_wa^-1 T_wb) ; 2 vec(q(T_ab)^* q(T_wa)^* q(T_wb)) ]   (6-vector),
/// translation first [m], then twice the vector part of the error quaternion (~ the rotation
/// vector [rad] for small errors), and its cost e^T I e with I the edge's information (same
/// order: translation, then rotation). The first node is held fixed (the gauge), and so is
/// any node added or marked fixed (a prior map's poses that a new session is anchored to).
///
/// Surviving a false loop: loop edges go through a robust loss on their whitened error
/// (`loop_loss`, Cauchy by default: rho(s) = c^2 log(1 + s / c^2) with s = e^T I e and c the
/// scale), so an edge that disagrees with the odometry by many standard deviations pulls
/// with a force that falls off instead of growing; odometry edges are squared (never
/// robust: they are what the loop edges are checked against). loop_edge_errors() gives each
/// loop edge's whitened error after an optimisation, to report or drop outliers.
///
/// Not thread-safe: a robot's process guards it (e.g. with the map's lock).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "posegraph/pose_graph_config.h"

namespace lidarpr::posegraph {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct Edge {
  std::int64_t from = 0, to = 0;
  Eigen::Isometry3d T_from_to = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Identity();  ///< translation, then rotation
  bool loop = false;                            ///< a loop edge (robust loss) or odometry
};

struct OptimizationReport {
  int iterations = 0;
  double initial_cost = 0;  ///< Ceres's cost, 0.5 sum of rho(e^T I e), before
  double final_cost = 0;    ///< and after
  double time_s = 0;        ///< wall time of the solve
  bool converged = false;   ///< Ceres's convergence tests met (not a budget that ran out)
};

class PoseGraph {
 public:
  explicit PoseGraph(PoseGraphConfig config = {});

  /// Adds a node at its initial pose estimate; returns its id (0, 1, 2, ...). A `fixed`
  /// node keeps its pose in every optimisation. Throws lidarpr::Error for a pose that is not
  /// a finite rigid transform (the graph unchanged).
  std::int64_t add_node(const Eigen::Isometry3d& T_world_node, bool fixed = false);
  /// Holds node `id` fixed, or frees it (node 0 stays fixed whatever this says: the gauge).
  void set_fixed(std::int64_t id, bool fixed);
  bool fixed(std::int64_t id) const;
  /// Moves nodes first .. size() - 1 rigidly: T_world_node becomes T * T_world_node (a
  /// session's nodes, once it is known where its frame lies in the map's). Throws for an
  /// unknown node or a T that is not a finite rigid transform.
  void transform_nodes(std::int64_t first, const Eigen::Isometry3d& T);

  /// Adds an edge measuring the pose of `to` in the frame of `from`. Throws lidarpr::Error,
  /// the graph unchanged, for an unknown node, an edge from a node to itself, a measurement
  /// that is not a finite rigid transform, or an information matrix that is not finite,
  /// symmetric and positive definite.
  void add_odometry_edge(std::int64_t from, std::int64_t to, const Eigen::Isometry3d& T_from_to,
                         const Matrix6d& information);
  void add_loop_edge(std::int64_t from, std::int64_t to, const Eigen::Isometry3d& T_from_to,
                     const Matrix6d& information);

  /// Optimises every pose but the first from the current estimates (so a robot calls it
  /// again after each accepted closure, continuing where the last one ended).
  OptimizationReport optimize();

  std::size_t size() const { return poses_.size(); }
  const std::vector<Edge>& edges() const { return edges_; }
  /// The current estimate of node `id` (the initial one until optimize()).
  Eigen::Isometry3d pose(std::int64_t id) const;
  std::vector<Eigen::Isometry3d> poses() const;

  /// The whitened error sqrt(e^T I e) of every loop edge at the current poses, in the order
  /// they were added: a few standard deviations for a consistent closure.
  std::vector<double> loop_edge_errors() const;

  /// Writes the graph into folder `dir` (created when missing; each file written to a
  /// temporary and renamed): nodes.npy [N, 7] float64, each node's current estimate as
  /// x y z qx qy qz qw; edges.npy [E, 46] float64, each edge as from, to, loop (0 / 1),
  /// tx ty tz qx qy qz qw of its measurement and its 36 information values row-major;
  /// fixed.npy [N] uint8, 1 for a node held fixed (absent when read: node 0 only). Saved
  /// beside a map (`lidarpr loop --optimize --save-map`), it is the map's trajectory.
  void save(const std::filesystem::path& dir) const;
  /// The graph save() wrote, solved with `config`. Throws lidarpr::Error naming the file and
  /// row for a missing file, a wrong shape, a node id that is not an existing node, or any
  /// value add_node() / add_edge() refuse.
  static PoseGraph load(const std::filesystem::path& dir, PoseGraphConfig config = {});

 private:
  /// Position and unit quaternion (x, y, z, w: Eigen's storage) of a node, Ceres's blocks.
  struct NodeState {
    Eigen::Vector3d position;
    Eigen::Quaterniond rotation;
  };
  void add_edge(std::int64_t from, std::int64_t to, const Eigen::Isometry3d& T_from_to,
                const Matrix6d& information, bool loop);
  double whitened_error(const Edge& edge) const;

  /// Node `id` after checking it exists (`what` names the caller in the error).
  std::size_t node_index(std::int64_t id, const char* what) const;

  PoseGraphConfig config_;
  std::vector<NodeState> poses_;
  std::vector<std::uint8_t> fixed_;  ///< Per node: held fixed
  std::vector<Edge> edges_;
};

}  // namespace lidarpr::posegraph
