#include "train/point_perturbation.h"

#include "core/rng.h"

namespace lidarpr::train {

data::Scan perturb_points(const data::Scan& scan, const PointPerturbation& points) {
  Rng rng(points.seed);
  data::Scan out;
  out.points.reserve(scan.size());
  if (scan.has_ring()) out.ring.reserve(scan.size());
  if (scan.has_time()) out.time.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (points.dropout > 0.0 && rng.bernoulli(points.dropout)) continue;
    data::Point p = scan.points[i];
    if (points.jitter_m > 0.0) {
      p.x += static_cast<float>(rng.normal(0.0, points.jitter_m));
      p.y += static_cast<float>(rng.normal(0.0, points.jitter_m));
      p.z += static_cast<float>(rng.normal(0.0, points.jitter_m));
    }
    out.points.push_back(p);
    if (scan.has_ring()) out.ring.push_back(scan.ring[i]);
    if (scan.has_time()) out.time.push_back(scan.time[i]);
  }
  return out;
}

}  // namespace lidarpr::train
