#pragma once
/// \file
/// Settings of the pose graph (YAML section `pose_graph`): the solver's (pose_graph.h), and
/// how `lidarpr loop --optimize` weighs its edges: the odometry's noise per metre driven and
/// the registration's fit of a verified closure (posegraph/information.h). Plain structs
/// with defaults, readable without Ceres; the YAML binding is
/// config/schemas/pose_graph_schema.h.

namespace lidarpr::posegraph {

enum class LoopLoss {
  kNone,    ///< squared, as the odometry edges (a false closure bends the whole graph)
  kHuber,   ///< quadratic up to the scale, then linear
  kCauchy,  ///< logarithmic beyond the scale (the default)
};

struct PoseGraphConfig {
  LoopLoss loop_loss = LoopLoss::kCauchy;
  /// Scale of the loop loss, in standard deviations of the whitened error (sqrt(e^T I e)):
  /// 3, about the 90 % quantile of a 6-DoF error (sqrt of chi2(6) 0.9 = 10.6), so that a
  /// closure within its uncertainty pulls at full strength.
  double loop_loss_scale = 3.0;
  int max_iterations = 100;  ///< Levenberg-Marquardt iterations per optimize()
  double max_time_s = 0;     ///< wall-time budget of one optimize() [s]; 0: none
};

/// The odometry's uncertainty over one step of `d` metres: each translation axis sigma
/// translation_per_m * d + min_translation_m, each rotation axis rotation_deg_per_m * d +
/// min_rotation_deg. It must cover the drift the odometry really has (systematic parts
/// included), or the closures cannot bend the graph far enough.
struct OdometryNoiseModel {
  double translation_per_m = 0.02;   ///< [m / m]
  double rotation_deg_per_m = 0.02;  ///< [deg / m]
  double min_translation_m = 0.01;   ///< [m]: a robot standing still still has some
  double min_rotation_deg = 0.01;    ///< [deg]
};

/// A verified closure's uncertainty from its registration: each translation axis sigma
/// max(min_translation_m, sqrt(fitness)) (the RMS distance of the inliers: a loose fit is
/// trusted less), each rotation axis that over lever_m (a rotation moving the points at
/// lever_m by the translation's sigma).
struct ClosureNoiseModel {
  double min_translation_m = 0.05;  ///< [m]
  double lever_m = 10.0;            ///< [m]
};

/// What `lidarpr loop --optimize` builds from a replay (experiment/loop_graph.h).
struct PoseGraphSettings {
  bool optimize = false;  ///< Build the graph and optimise it after every accepted closure
  PoseGraphConfig solver;
  OdometryNoiseModel odometry;
  ClosureNoiseModel closure;
  /// False closures added on purpose (a benchmark of the robust loss): this many loop edges,
  /// at random scans of the second half, to a random scan at least 50 m away (ground truth;
  /// the farthest in a smaller world), measuring the
  /// identity with the tightest closure information, as a registration that matched a
  /// look-alike would.
  int inject_false_closures = 0;
};

}  // namespace lidarpr::posegraph
