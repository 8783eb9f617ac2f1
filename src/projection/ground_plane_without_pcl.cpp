// RANSAC ground removal in a build without PCL (LIDARPR_WITH_PCL=OFF).
#include "core/build_features.h"
#include "projection/preprocess.h"

namespace lidarpr::projection {

std::vector<std::uint8_t> ransac_ground_mask(const std::vector<data::Point>&, const GroundConfig&) {
  build::fail_without("PCL", "preprocess.ground.method ransac",
                      "choose preprocess.ground.method none or height, or build with PCL");
}

}  // namespace lidarpr::projection
