#include "sim/lidar.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace lidarpr::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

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
  const double value =
      reflectivity * (0.2 + 0.8 * std::abs(cos_incidence)) * std::exp(-range / 150.0);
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
      if (!hit) continue;
      const double range = hit->t + noise;
      if (range < model_.min_range || range > model_.max_range) continue;
      const double ratio = hit->t / model_.max_range;
      if (drop < noise_.dropout * (1.0 + 2.0 * ratio * ratio))
        continue;  // weak far returns drop more
      const Eigen::Vector3d p = range * d;
      const double cos_incidence = -ray.direction.dot(hit->normal);
      scan.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                             static_cast<float>(p.z()),
                             intensity(hit->reflectivity, cos_incidence, hit->t)});
      scan.ring.push_back(static_cast<std::uint16_t>(laser));
      scan.time.push_back(static_cast<float>(noise_.sweep_period * static_cast<double>(j) /
                                             static_cast<double>(steps)));
      if (hit_primitive != nullptr) hit_primitive->push_back(hit->primitive);
    }
  }
  return scan;
}

}  // namespace lidarpr::sim
