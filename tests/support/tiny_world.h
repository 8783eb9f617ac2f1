#pragma once
/// \file
/// The tiny simulated world several test binaries share: VLP-16, a 75 m loop driven twice
/// with a frame every 5 m (15 frames a lap, 0.5 s apart), session "00" and session "01"
/// 3.5 m to the left with a little change.

#include <string>

#include "sim/sim_config.h"

namespace lidarpr::testing {

inline sim::SimulationConfig tiny_two_session_world(const std::string& root = "") {
  sim::SimulationConfig config;
  config.format = sim::DatasetFormat::kKitti;
  config.root = root;
  config.sensor = "vlp16";
  config.threads = 2;
  config.trajectory.length = 75;
  config.trajectory.laps = 2;
  config.trajectory.frame_distance = 5;
  config.sessions = {sim::SessionConfig{"00", false, 0.0, 0.0, true, true, true, 0.0},
                     sim::SessionConfig{"01", false, 3.5, 0.3, true, true, true, 0.0}};
  return config;
}

}  // namespace lidarpr::testing
