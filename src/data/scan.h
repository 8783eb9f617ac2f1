#pragma once
/// \file
/// A LiDAR scan in its sensor frame (x forward, y left, z up, metres).

#include <cstdint>
#include <vector>

namespace lidarpr::data {

/// One return; the layout of a KITTI .bin record (4 x float32), so KITTI scans load with
/// a single copy.
struct Point {
  float x = 0, y = 0, z = 0;
  float intensity = 0;  ///< Sensor reflectance/intensity, roughly [0, 1]
};
static_assert(sizeof(Point) == 16, "Point must match the KITTI record layout");

struct Scan {
  std::vector<Point> points;
  std::vector<std::uint16_t> ring;  ///< Laser id per point; empty when the format has none
  std::vector<float> time;          ///< Seconds from the scan stamp per point; empty when none

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_ring() const { return !ring.empty(); }
  bool has_time() const { return !time.empty(); }
};

}  // namespace lidarpr::data
