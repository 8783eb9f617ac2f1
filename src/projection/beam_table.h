#pragma once
/// \file
/// Nearest-beam lookup for the range and front views: the paper assigns each point the
/// image row of the beam whose elevation is closest to the point's elevation.

#include <vector>

#include "data/sensor_model.h"

namespace lidarpr::projection {

class BeamTable {
 public:
  /// Throws lidarpr::Error when the sensor has no beams.
  explicit BeamTable(const data::SensorModel& sensor);

  int rows() const { return static_cast<int>(elevations_deg_.size()); }
  /// Row (0 = highest beam) of the beam nearest to `elevation_deg`; ties go to the upper
  /// beam. Elevations beyond the table map to the first or last row.
  int row_of(double elevation_deg) const;
  /// Elevation of row `row` [deg].
  double elevation_deg(int row) const { return elevations_deg_[static_cast<std::size_t>(row)]; }

 private:
  std::vector<double> elevations_deg_;  ///< Top-down (descending)
  std::vector<double> boundaries_deg_;  ///< Midpoints between neighbouring rows, descending
};

}  // namespace lidarpr::projection
