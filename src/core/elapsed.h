#pragma once
/// \file
/// Wall time since a point, for the per-stage times the recognizer, the replay and the
/// pose graph report.

#include <chrono>

namespace lidarpr {

/// Milliseconds of steady_clock since `start`.
inline double milliseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace lidarpr
