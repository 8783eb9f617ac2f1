// PCL's registration in a build without PCL (LIDARPR_WITH_PCL=OFF): the recognizer calls it
// only when loop.policy.verification.method is icp or gicp; fast_gicp needs no PCL.
#include "core/build_features.h"
#include "recognition/pcl_registration.h"

namespace lidarpr::recognition {

PclRegistration register_with_pcl(const VerificationCloud&, const VerificationCloud&,
                                  const Eigen::Isometry3d&, const VerificationConfig&) {
  build::fail_without("PCL", "loop.policy.verification.method icp and gicp",
                      "use method fast_gicp (lidarpr's own), or build with PCL");
}

}  // namespace lidarpr::recognition
