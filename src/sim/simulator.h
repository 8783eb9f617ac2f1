#pragma once
/// \file
/// The simulator end to end: base trajectory and world from the config and seed, one
/// changed world and frame list per session, scans cast by worker threads (one frame per
/// task, each with its own random stream, so output does not depend on the thread count)
/// and written by a DatasetWriter.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/output_config.h"
#include "data/sensor_model.h"
#include "sim/lidar.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"
#include "sim/world.h"
#include "sim/world_builder.h"
#include "sim/world_changes.h"

namespace lidarpr::sim {

struct Session {
  SessionConfig config;
  World world;                       ///< Static geometry with this session's changes
  std::vector<DynamicAgent> agents;  ///< Moving objects
  std::vector<FramePose> frames;
};

struct SimulationSummary {
  std::size_t frames = 0;
  std::size_t points = 0;
  double seconds = 0;  ///< Wall time of casting and writing
};

class Simulation {
 public:
  /// Validates the config (sensor name, sessions) and builds worlds and trajectories.
  Simulation(const SimulationConfig& config, std::uint64_t seed);

  const SimulationConfig& config() const { return config_; }
  const data::SensorModel& sensor() const { return lidar_.model(); }
  const BaseTrajectory& trajectory() const { return base_; }
  const WorldModel& base_world() const { return world_; }
  const std::vector<Session>& sessions() const { return sessions_; }

  /// Casts frame `frame` of session `session` (deterministic: the frame's own stream).
  data::Scan scan(std::size_t session, std::size_t frame,
                  std::vector<std::int32_t>* hit_primitive = nullptr) const;

  /// Writes every session under config().root in config().format with config().threads
  /// workers (0 = all hardware threads); one progress bar per session.
  SimulationSummary write(ProgressMode progress = ProgressMode::kOff,
                          double progress_interval = 5.0) const;

 private:
  SimulationConfig config_;
  std::uint64_t seed_;
  LidarSimulator lidar_;
  BaseTrajectory base_;
  WorldModel world_;
  std::vector<Session> sessions_;
};

}  // namespace lidarpr::sim
