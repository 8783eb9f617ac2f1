#include "core/build_features.h"

#include <spdlog/spdlog.h>

#include <mutex>
#include <set>
#include <string>

#include "core/error.h"

namespace lidarpr::build {

namespace {

std::string option_name(std::string_view library) {
  std::string upper;
  for (const char c : library) {
    if (c >= 'a' && c <= 'z') {
      upper += static_cast<char>(c - 'a' + 'A');
    } else {
      upper += c;
    }
  }
  return "LIDARPR_WITH_" + upper;
}

/// ROS bags (src/rosbag, dataset.format rosbag): a definition of this file only, so that
/// LIDARPR_WITH_ROSBAG does not change every other file's flags.
constexpr bool kWithRosbag = LIDARPR_HAVE_ROSBAG != 0;

}  // namespace

std::string_view features_summary() {
  static const std::string summary =
      std::string(kWithPcl ? "PCL" : "no PCL") + (kWithOpenCv ? ", OpenCV" : ", no OpenCV") +
      (kWithCeres ? ", Ceres" : ", no Ceres") + (kWithRosbag ? ", ROS bags" : ", no ROS bags");
  return summary;
}

void fail_without(std::string_view library, std::string_view what, std::string_view instead) {
  fail("{} needs {}, and this lidarpr was built without it ({}=OFF); {}", what, library,
       option_name(library), instead);
}

void warn_once_without(std::string_view library, std::string_view what) {
  static std::mutex mutex;
  static std::set<std::string> warned;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!warned.insert(std::string(what)).second) return;
  }
  spdlog::warn("{} not written: this lidarpr was built without {} ({}=OFF)", what, library,
               option_name(library));
}

}  // namespace lidarpr::build
