#pragma once
/// \file
/// Configuration of the LiDAR simulator (YAML section `simulation`). Plain structs with
/// defaults; the YAML binding is config/schemas/sim_schema.h. The random seed is the
/// experiment's top-level `seed`: every stream is derived from it by name.

#include <string>
#include <vector>

#include "data/dataset_config.h"

namespace lidarpr::sim {

enum class WorldPreset { kOutdoor, kWarehouse };
/// The dataset layouts the simulator writes are the ones the data layer reads.
using data::DatasetFormat;
enum class TrajectorySource { kGenerated, kFile };
enum class TrajectoryShape { kLoop, kFigureEight, kOutAndBack };
enum class FrameSpacing { kDistance, kTime };

struct TrajectoryConfig {
  TrajectorySource source = TrajectorySource::kGenerated;
  TrajectoryShape shape = TrajectoryShape::kLoop;  ///< Generated path shape
  double length = 400.0;  ///< Generated: path length of one lap (one way) [m]
  int laps = 2;           ///< Generated: loops driven (loop, figure-eight); revisits need >= 2
  double speed = 10.0;    ///< Generated: driving speed [m/s], sets timestamps
  /// File source: KITTI-style 3x4 poses (cam0 frame, as
  /// ../shared/data/trajectories/kitti_XX_poses.txt); converted to LiDAR poses with KITTI's Tr of
  /// sequences 00-02.
  std::string poses_file;
  std::string times_file;  ///< File source: seconds per pose line; empty = 10 Hz
  FrameSpacing spacing = FrameSpacing::kDistance;
  double frame_distance = 2.0;  ///< Spacing kDistance: path length between frames [m]
  double frame_interval = 0.1;  ///< Spacing kTime: time between frames [s]
  int max_frames = 0;           ///< Frames per session at most; 0 = the whole trajectory
};

/// Sensor placement and measurement errors (the beam table comes from `sensor`).
struct SensorNoiseConfig {
  double mount_height = 1.73;  ///< Optical centre above the ground [m] (KITTI)
  double range_noise = 0.02;   ///< Standard deviation of the range error [m]
  double dropout = 0.02;       ///< Probability that a return is lost
  double sweep_period = 0.1;   ///< One revolution [s]; sets per-point time
  /// Move returns by the relief of the surfaces they hit (sim/surface.h); off leaves the
  /// analytic surfaces exact (tests of the geometry).
  bool surface_relief = true;
};

/// One traversal of the world. Changes are drawn relative to the base world, so two
/// sessions with `change: 0` and the same trajectory settings see identical geometry.
struct SessionConfig {
  std::string name = "00";  ///< Sequence name (KITTI: two digits; NCLT: a date folder)
  bool reverse = false;     ///< Drive the trajectory backwards (reverse-direction revisits)
  /// Extra offset to the left of the session's own driving lane [m]: the right-hand lane in
  /// its direction of travel, so a reverse session at 0 drives the opposite lane, and a
  /// reverse session at 3.5 drives the line the forward sessions at 0 drive.
  double lateral_offset = 0.0;
  double change = 0.0;           ///< Amount of change w.r.t. the base world, 0 (none) .. 1 (heavy)
  bool parked = true;            ///< Apply `change` to parked cars / movable goods (moved, removed)
  bool vegetation = true;        ///< Apply `change` to tree crowns (grown, thinned, bare)
  bool construction = true;      ///< Apply `change` to buildings / racks (removed, replaced, added)
  double dynamic_density = 0.0;  ///< Moving pedestrians and vehicles per 100 m of path
};

struct SimulationConfig {
  WorldPreset world = WorldPreset::kOutdoor;
  DatasetFormat format = DatasetFormat::kKitti;
  std::string root = "data/sim";  ///< Dataset root written in the native layout of `format`
  std::string sensor = "hdl64e";  ///< A data::sensor_model_preset name
  int threads = 0;                ///< Worker threads; 0 = all hardware threads
  double road_width = 7.0;        ///< Outdoor: road width [m]; warehouse: aisle width
  int block_variety = 4;          ///< Street block templates; fewer = more look-alike places
  TrajectoryConfig trajectory;
  SensorNoiseConfig noise;
  std::vector<SessionConfig> sessions{SessionConfig{},
                                      SessionConfig{"01", false, 3.5, 0.3, true, true, true, 1.0}};
};

}  // namespace lidarpr::sim
