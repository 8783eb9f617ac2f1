#pragma once
/// \file
/// Geometric verification of a loop closure: the query scan is registered onto the
/// candidate's, starting from an initial relative pose (the pose estimates' when both exist),
/// and the closure accepted when the registration converged onto a good overlap. Methods
/// (loop_config.h): lidarpr's own GICP (gicp.h, no PCL needed; the fast one), or PCL's ICP
/// and GICP, which stay in geometric_verification_pcl.cpp (their headers drag in Boost).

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
  int iterations = 0;  ///< Registration iterations (lidarpr's GICP; 0 for PCL's methods)
};

/// The scan's points, voxel-downsampled to `voxel_size_m` (the centroid of each occupied
/// voxel of a grid aligned with the sensor frame's origin, as PCL's VoxelGrid; 0 = every
/// point), in its sensor frame, ordered by voxel. Points with a non-finite coordinate, and
/// points more than 2^20 voxels from the sensor (524 km at 0.5 m), are dropped.
VerificationCloud verification_cloud(const data::Scan& scan, double voxel_size_m);

/// Adds what config.method registers with and the cloud lacks: the plane normals of
/// lidarpr's GICP (config.normal_neighbours); nothing for PCL's methods, which compute their
/// own at every registration. The recognizer does it once per place, the first time the
/// place's cloud is registered, and keeps the result in the map.
void prepare_for_registration(VerificationCloud& cloud, const VerificationConfig& config);

/// Registers `query` onto `candidate` with config.method from `initial_T_candidate_query`
/// and scores the result. A cloud without the normals the method needs gets them for this
/// call (slower: prepare_for_registration keeps them). Throws lidarpr::Error for kNone, an
/// empty cloud, or PCL's methods in a build without PCL.
VerificationResult verify(const VerificationCloud& query, const VerificationCloud& candidate,
                          const Eigen::Isometry3d& initial_T_candidate_query,
                          const VerificationConfig& config);

}  // namespace lidarpr::recognition
