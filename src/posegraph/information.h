#pragma once
/// \file
/// The information matrices (inverse covariances, translation then rotation, as
/// pose_graph.h orders them) of the edges a replay feeds the graph: an odometry step from
/// the noise model of pose_graph_config.h, a verified closure from its registration's fit.
/// Both diagonal: the axes are taken as independent.

#include <Eigen/Geometry>

#include "posegraph/pose_graph.h"
#include "posegraph/pose_graph_config.h"

namespace lidarpr::posegraph {

/// The information of an odometry edge measuring `step` (its length sets the sigmas).
Matrix6d odometry_information(const Eigen::Isometry3d& step, const OdometryNoiseModel& model);

/// The information of a closure whose registration fitted with `fitness_m2` (the mean
/// squared inlier distance). Throws lidarpr::Error for a fitness that is negative or not
/// finite.
Matrix6d closure_information(double fitness_m2, const ClosureNoiseModel& model);

}  // namespace lidarpr::posegraph
