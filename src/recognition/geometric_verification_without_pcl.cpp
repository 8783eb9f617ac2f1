// Geometric verification in a build without PCL (LIDARPR_WITH_PCL=OFF): the place
// recognizer calls these only when loop.verification.method is icp or gicp.
#include "core/build_features.h"
#include "recognition/geometric_verification.h"

namespace lidarpr::recognition {

namespace {
constexpr const char* kInstead = "set loop.verification.method: none, or build with PCL";
}  // namespace

VerificationCloud verification_cloud(const data::Scan&, double) {
  build::fail_without("PCL", "loop.verification (ICP/GICP)", kInstead);
}

VerificationResult verify(const VerificationCloud&, const VerificationCloud&,
                          const Eigen::Isometry3d&, const VerificationConfig&) {
  build::fail_without("PCL", "loop.verification (ICP/GICP)", kInstead);
}

}  // namespace lidarpr::recognition
