#pragma once
/// \file
/// PCL's ICP and GICP behind a PCL-free declaration (internal to the recognition module):
/// geometric_verification_pcl.cpp defines it, geometric_verification_without_pcl.cpp
/// fails saying which build option brings it back.

#include <Eigen/Geometry>

#include "recognition/loop_config.h"
#include "recognition/place_map.h"

namespace lidarpr::recognition {

struct PclRegistration {
  Eigen::Isometry3d T_candidate_query = Eigen::Isometry3d::Identity();
  bool converged = false;
};

/// Registers `query` onto `candidate` with PCL (config.method kIcp or kGicp).
PclRegistration register_with_pcl(const VerificationCloud& query,
                                  const VerificationCloud& candidate,
                                  const Eigen::Isometry3d& initial_T_candidate_query,
                                  const VerificationConfig& config);

}  // namespace lidarpr::recognition
