// The rosbag format in a build without the ROS bag reader (LIDARPR_WITH_ROSBAG=OFF).
#include <fmt/format.h>

#include "core/build_features.h"
#include "data/recording_summary.h"
#include "data/sequence_formats.h"

namespace lidarpr::data {
namespace {

[[noreturn]] void refuse_without_rosbag(const std::string& name) {
  build::fail_without("rosbag", fmt::format("recording '{}' (dataset.format rosbag)", name),
                      "install libbz2-dev, liblz4-dev, libzstd-dev and libsqlite3-dev "
                      "(scripts/install_deps.sh) and build again");
}

}  // namespace

namespace detail {
std::unique_ptr<Sequence> open_rosbag_sequence(const DatasetConfig& /*config*/,
                                               const std::string& name) {
  refuse_without_rosbag(name);
}
}  // namespace detail

RecordingSummary summarise_recording(const DatasetConfig& /*config*/, const std::string& name) {
  refuse_without_rosbag(name);
}

}  // namespace lidarpr::data
