#pragma once
/// \file
/// Geometric verification of a loop closure: the query scan is registered onto the
/// candidate's with PCL's ICP or GICP, starting from the relative pose of their pose
/// estimates. PCL stays in geometric_verification_pcl.cpp (its headers drag in Boost).

#include <Eigen/Geometry>

#include "data/scan.h"
#include "recognition/loop_config.h"
#include "recognition/place_map.h"

namespace lidarpr::recognition {

struct VerificationResult {
  bool converged = false;
  /// Share of the aligned query's points with a candidate point within inlier_distance_m.
  double overlap = 0;
  /// Mean squared distance of those inliers [m^2]; +inf when there is none.
  double fitness = 0;
  /// The query's sensor frame in the candidate's: p_candidate = T_candidate_query * p_query.
  Eigen::Isometry3d T_candidate_query = Eigen::Isometry3d::Identity();
  /// Converged, overlap >= min_overlap and fitness <= max_fitness.
  bool accepted = false;
};

/// The scan's points, voxel-downsampled to `voxel_size_m` (one centroid per occupied
/// voxel; 0 = every point), in its sensor frame. Points with a non-finite coordinate are
/// dropped.
VerificationCloud verification_cloud(const data::Scan& scan, double voxel_size_m);

/// Registers `query` onto `candidate` with config.method (kIcp or kGicp), from
/// `initial_T_candidate_query`. Throws lidarpr::Error for kNone or an empty cloud.
VerificationResult verify(const VerificationCloud& query, const VerificationCloud& candidate,
                          const Eigen::Isometry3d& initial_T_candidate_query,
                          const VerificationConfig& config);

}  // namespace lidarpr::recognition
