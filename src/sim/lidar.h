#pragma once
/// \file
/// Spinning-LiDAR ray casting: one ray per (laser, azimuth step) of the sensor model's
/// beam table, surface relief, range noise, dropout, and intensity from material
/// reflectivity (with its texture), incidence angle and range, with per-return speckle.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "data/scan.h"
#include "data/sensor_model.h"
#include "sim/sim_config.h"
#include "sim/world.h"

namespace lidarpr::sim {

class LidarSimulator {
 public:
  /// Throws lidarpr::Error for a model without beams or azimuth samples < 1.
  LidarSimulator(data::SensorModel model, SensorNoiseConfig noise);

  /// One revolution from T_world_sensor. Points are in the sensor frame (x forward,
  /// y left, z up), stored laser by laser from the highest beam down, each laser's
  /// firings in spin order (clockwise seen from above, starting behind the sensor);
  /// ring = laser id, time = seconds from the sweep start. `rng` draws noise and dropout.
  /// When `hit_primitive` is given it receives, per point, World::Hit::primitive.
  data::Scan scan(const World& world, const Eigen::Isometry3d& T_world_sensor, Rng& rng,
                  const std::vector<Primitive>* dynamic = nullptr,
                  std::vector<std::int32_t>* hit_primitive = nullptr) const;

  const data::SensorModel& model() const { return model_; }
  /// Unit direction of (laser, azimuth step) in the sensor frame.
  const Eigen::Vector3d& direction(int laser, int step) const {
    return directions_[static_cast<std::size_t>(laser) *
                           static_cast<std::size_t>(model_.azimuth_samples) +
                       static_cast<std::size_t>(step)];
  }

  /// Expected intensity in [0, 1] of a return: reflectivity * (0.45 + 0.55 cos(incidence)) *
  /// exp(-range / 50 m) * (1 - exp(-(range / 2.5 m)^2)). Rough outdoor surfaces scatter
  /// less like a Lambertian plane than like a half-diffuse one, so a grazing return keeps
  /// about half its strength; the last factor is the receiver's near-field loss (emitter
  /// and detector side by side see little of a spot closer than a few metres). scan()
  /// multiplies it by the laser's gain and speckle and subtracts the noise floor.
  static float intensity(float reflectivity, double cos_incidence, double range);

 private:
  data::SensorModel model_;
  SensorNoiseConfig noise_;
  std::vector<int> order_;                   // laser ids, highest beam first
  std::vector<double> gain_;                 // per laser: intensity gain of its detector
  std::vector<Eigen::Vector3d> directions_;  // [laser][step]
};

}  // namespace lidarpr::sim
