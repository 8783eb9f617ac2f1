// Projection previews in a build without OpenCV (LIDARPR_WITH_OPENCV=OFF).
#include "core/build_features.h"
#include "projection/preview.h"

namespace lidarpr::projection {

void write_preview_png(const std::vector<PreviewTile>&, const std::filesystem::path& path) {
  build::fail_without("OpenCV", "the preview " + path.string(), "build with OpenCV");
}

}  // namespace lidarpr::projection
