#pragma once
/// \file
/// The optional dependencies this lidarpr was built with (CMake options LIDARPR_WITH_PCL,
/// LIDARPR_WITH_OPENCV and LIDARPR_WITH_CERES, defined on lidarpr::core for every module). A build
/// without one keeps every other feature; what needs it fails with a message that says so, or, for
/// an output nobody asked for by name (a PNG plot beside the CSV), logs once that it was not
/// written.

#include <string_view>

#ifndef LIDARPR_HAVE_PCL
#error "LIDARPR_HAVE_PCL is defined by src/core/CMakeLists.txt"
#endif
#ifndef LIDARPR_HAVE_OPENCV
#error "LIDARPR_HAVE_OPENCV is defined by src/core/CMakeLists.txt"
#endif
#ifndef LIDARPR_HAVE_CERES
#error "LIDARPR_HAVE_CERES is defined by src/core/CMakeLists.txt"
#endif

namespace lidarpr::build {

inline constexpr bool kWithPcl = LIDARPR_HAVE_PCL != 0;
inline constexpr bool kWithOpenCv = LIDARPR_HAVE_OPENCV != 0;
/// Ceres: the pose graph (src/posegraph), a library only a build with it has.
inline constexpr bool kWithCeres = LIDARPR_HAVE_CERES != 0;

/// "PCL, OpenCV, Ceres, ROS bags" / "no PCL, OpenCV, no Ceres, no ROS bags" ...: for
/// `lidarpr --version`.
std::string_view features_summary();

/// Throws lidarpr::Error: "`what` needs `library`, and this lidarpr was built without it
/// (LIDARPR_WITH_<LIBRARY>=OFF); `instead`".
[[noreturn]] void fail_without(std::string_view library, std::string_view what,
                               std::string_view instead);

/// Logs a warning the first time `what` is skipped in this process (one line per `what`).
void warn_once_without(std::string_view library, std::string_view what);

}  // namespace lidarpr::build
