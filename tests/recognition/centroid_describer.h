#pragma once
// A describer for the recognizer's logic in tests (no model): the scan's centroid.

#include <cmath>
#include <vector>

#include "core/error.h"
#include "recognition/scan_describer.h"

namespace lidarpr::testing {

/// The scan's centroid as a unit 4-vector, so scans of one place are near and scans of
/// places far apart are not.
class CentroidDescriber : public recognition::ScanDescriber {
 public:
  const recognition::DescriberIdentity& identity() const override { return identity_; }
  std::vector<float> describe(const data::Scan& scan, recognition::StageTimes*) override {
    if (scan.empty()) fail("cannot describe an empty scan");
    double x = 0, y = 0, z = 0;
    for (const auto& p : scan.points) x += p.x, y += p.y, z += p.z;
    const double n = static_cast<double>(scan.size());
    std::vector<float> d = {static_cast<float>(x / n / 10), static_cast<float>(y / n / 10),
                            static_cast<float>(z / n), 1.0f};
    float norm = 0;
    for (float v : d) norm += v * v;
    for (float& v : d) v /= std::sqrt(norm);
    return d;
  }

 private:
  recognition::DescriberIdentity identity_{"centroid", 4, "", "", "", ""};
};

}  // namespace lidarpr::testing
