#include "projection/beam_table.h"

#include <algorithm>
#include <functional>

#include "core/error.h"

namespace lidarpr::projection {

BeamTable::BeamTable(const data::SensorModel& sensor) {
  if (sensor.elevations_deg.empty()) fail("sensor model '{}' has no beams", sensor.name);
  for (const int laser : sensor.rows_top_down()) {
    elevations_deg_.push_back(sensor.elevations_deg[static_cast<std::size_t>(laser)]);
  }
  for (std::size_t i = 1; i < elevations_deg_.size(); ++i) {
    boundaries_deg_.push_back(0.5 * (elevations_deg_[i - 1] + elevations_deg_[i]));
  }
}

int BeamTable::row_of(double elevation_deg) const {
  // Boundaries descend; the row is the number of boundaries strictly above the elevation.
  const auto it = std::lower_bound(boundaries_deg_.begin(), boundaries_deg_.end(), elevation_deg,
                                   std::greater<double>());
  return static_cast<int>(it - boundaries_deg_.begin());
}

}  // namespace lidarpr::projection
