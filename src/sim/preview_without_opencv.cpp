// Scan previews in a build without OpenCV (LIDARPR_WITH_OPENCV=OFF).
#include "core/build_features.h"
#include "sim/preview.h"

namespace lidarpr::sim {

namespace {
constexpr const char* kInstead =
    "leave out --preview (the dataset is written), or build with OpenCV";
}  // namespace

void write_bev_png(const std::filesystem::path& path, const data::Scan&, double, int) {
  build::fail_without("OpenCV", "the BEV preview " + path.string(), kInstead);
}

void write_range_png(const std::filesystem::path& path, const data::Scan&, const data::SensorModel&,
                     int, int) {
  build::fail_without("OpenCV", "the range preview " + path.string(), kInstead);
}

}  // namespace lidarpr::sim
