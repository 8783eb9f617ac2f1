#pragma once
/// \file
/// A scan as the same sensor turned about its vertical axis sees it, for the yaw tests.

#include <cmath>

#include "data/scan.h"

namespace lidarpr::testing {

/// The scan's points rotated by -yaw_deg about +z: the turned scan's pose in the original's
/// frame has that yaw.
inline data::Scan turned_scan(const data::Scan& scan, double yaw_deg) {
  data::Scan out = scan;
  const double c = std::cos(-yaw_deg * M_PI / 180.0), s = std::sin(-yaw_deg * M_PI / 180.0);
  for (auto& p : out.points) {
    const float x = p.x, y = p.y;
    p.x = static_cast<float>(c * x - s * y);
    p.y = static_cast<float>(s * x + c * y);
  }
  return out;
}

}  // namespace lidarpr::testing
