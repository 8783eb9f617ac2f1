// PCD output of the simulator in a build without PCL (LIDARPR_WITH_PCL=OFF).
#include "core/build_features.h"
#include "sim/dataset_writer.h"

namespace lidarpr::sim {

void write_pcd_scan(const std::filesystem::path& path, const data::Scan&) {
  build::fail_without("PCL", "simulation.format generic (PCD scans, writing " + path.string() + ")",
                      "choose simulation.format kitti, nclt or helipr, or build with PCL");
}

}  // namespace lidarpr::sim
