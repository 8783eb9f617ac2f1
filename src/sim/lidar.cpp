#include "sim/lidar.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "sim/surface.h"

namespace lidarpr::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Relative standard deviation of a return's intensity about its expected value (speckle,
// detector noise): KITTI's intensity spread on one surface is of this order.
constexpr double kSpeckle = 0.08;
// Weak readings come out as 0: KITTI's HDL-64E reports exactly 0 for 12 % of the returns
// inside the paper's ROI (20 % of the points a BEV pixel keeps) and few readings between 0
// and 0.2, so its intensities are a spike at 0 beside a mode at 0.3 - 0.4. Below the floor
// a reading is always 0; between the floor and the soft floor, with a probability falling
// linearly to 0.
constexpr double kDetectionFloor = 0.08;
constexpr double kSoftFloor = 0.18;
// Scale from expected intensity to the sensor's reading, fitted so that the simulated
// outdoor world's mean intensity inside the paper's ROI matches KITTI 00's (0.31).
constexpr double kReceiverGain = 1.6;
}  // namespace

LidarSimulator::LidarSimulator(data::SensorModel model, SensorNoiseConfig noise)
    : model_(std::move(model)), noise_(noise) {
  if (model_.rings() < 1) fail("sensor model '{}' has no beams", model_.name);
  if (model_.azimuth_samples < 1) {
    fail("sensor model '{}': azimuth_samples must be >= 1, got {}", model_.name,
         model_.azimuth_samples);
  }
  if (!(model_.max_range > model_.min_range)) {
    fail("sensor model '{}': max_range ({}) must exceed min_range ({})", model_.name,
         model_.max_range, model_.min_range);
  }
  order_ = model_.rows_top_down();
  // Per-laser detector gain: every laser a little different (the rings of a real scan's
  // intensity), and the HDL-64E's lower block, a separate bank of lasers and detectors,
  // reading darker than the upper one, as KITTI's scans do.
  gain_.resize(static_cast<std::size_t>(model_.rings()));
  for (int laser = 0; laser < model_.rings(); ++laser) {
    const double u = unit_interval(mix64(0x6A1E5ULL + static_cast<std::uint64_t>(laser)));
    const bool lower_block =
        model_.rings() == 64 && model_.elevations_deg[static_cast<std::size_t>(laser)] < -8.5;
    gain_[static_cast<std::size_t>(laser)] =
        kReceiverGain * (0.9 + 0.2 * u) * (lower_block ? 0.6 : 1.0);
  }
  const auto steps = static_cast<std::size_t>(model_.azimuth_samples);
  directions_.resize(static_cast<std::size_t>(model_.rings()) * steps);
  for (int laser = 0; laser < model_.rings(); ++laser) {
    const double elevation = model_.elevations_deg[static_cast<std::size_t>(laser)] * kPi / 180.0;
    for (std::size_t j = 0; j < steps; ++j) {
      const double azimuth = kPi - 2 * kPi * static_cast<double>(j) / static_cast<double>(steps);
      directions_[static_cast<std::size_t>(laser) * steps + j] =
          Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                          std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
    }
  }
}

float LidarSimulator::intensity(float reflectivity, double cos_incidence, double range) {
  const double value = reflectivity * (0.45 + 0.55 * std::abs(cos_incidence)) *
                       std::exp(-range / 50.0) * (1.0 - std::exp(-(range / 2.5) * (range / 2.5)));
  return static_cast<float>(std::clamp(value, 0.0, 1.0));
}

data::Scan LidarSimulator::scan(const World& world, const Eigen::Isometry3d& T_world_sensor,
                                Rng& rng, const std::vector<Primitive>* dynamic,
                                std::vector<std::int32_t>* hit_primitive) const {
  data::Scan scan;
  const auto steps = static_cast<std::size_t>(model_.azimuth_samples);
  scan.points.reserve(directions_.size());
  scan.ring.reserve(directions_.size());
  scan.time.reserve(directions_.size());
  if (hit_primitive != nullptr) hit_primitive->clear();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  Ray ray{T_world_sensor.translation(), Eigen::Vector3d::Zero()};
  for (int laser : order_) {
    for (std::size_t j = 0; j < steps; ++j) {
      const Eigen::Vector3d& d = directions_[static_cast<std::size_t>(laser) * steps + j];
      ray.direction = R * d;
      const auto hit = world.cast(ray, model_.max_range, dynamic);
      // Draw noise and dropout for every ray, hit or not, so one ray's outcome never
      // shifts the random numbers of the next.
      const double noise = noise_.range_noise > 0 ? rng.normal(0.0, noise_.range_noise) : 0.0;
      const double drop = rng.uniform();
      const double speckle = rng.normal(0.0, kSpeckle);
      const double weak = rng.uniform();
      if (!hit) continue;
      const Eigen::Vector3d at = ray.origin + hit->t * ray.direction;
      const double cos_incidence = -ray.direction.dot(hit->normal);
      const double range =
          (noise_.surface_relief ? rough_range(at, hit->t, cos_incidence, hit->roughness)
                                 : hit->t) +
          noise;
      if (range < model_.min_range || range > model_.max_range) continue;
      const double ratio = hit->t / model_.max_range;
      if (drop < noise_.dropout * (1.0 + 2.0 * ratio * ratio))
        continue;  // weak far returns drop more
      const Eigen::Vector3d p = range * d;
      const float reflectivity = textured_reflectivity(at, hit->reflectivity);
      double value = intensity(reflectivity, cos_incidence, hit->t) *
                     gain_[static_cast<std::size_t>(laser)] * (1.0 + speckle);
      if (value < kDetectionFloor || weak < (kSoftFloor - value) / (kSoftFloor - kDetectionFloor)) {
        value = 0.0;
      }
      scan.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                             static_cast<float>(p.z()),
                             static_cast<float>(std::clamp(value, 0.0, 1.0))});
      scan.ring.push_back(static_cast<std::uint16_t>(laser));
      scan.time.push_back(static_cast<float>(noise_.sweep_period * static_cast<double>(j) /
                                             static_cast<double>(steps)));
      if (hit_primitive != nullptr) hit_primitive->push_back(hit->primitive);
    }
  }
  return scan;
}

}  // namespace lidarpr::sim
