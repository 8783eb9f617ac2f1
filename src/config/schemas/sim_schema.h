#pragma once
/// \file
/// YAML binding of the simulator's config (section `simulation`).

#include <algorithm>
#include <set>

#include "config/schema.h"
#include "data/sensor_model.h"
#include "sim/sim_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<sim::TrajectoryConfig> {
  static void describe(Fields<sim::TrajectoryConfig>& f) {
    using T = sim::TrajectoryConfig;
    f.add_enum(
        "source", &T::source,
        {{"generated", sim::TrajectorySource::kGenerated}, {"file", sim::TrajectorySource::kFile}},
        "generated path, or a real KITTI poses file (poses_file)");
    f.add_enum("shape", &T::shape,
               {{"loop", sim::TrajectoryShape::kLoop},
                {"figure_eight", sim::TrajectoryShape::kFigureEight},
                {"out_and_back", sim::TrajectoryShape::kOutAndBack}},
               "generated path shape (loops and figure-eights revisit with laps >= 2; out_and_back "
               "revisits in reverse)");
    f.add("length", &T::length, "generated: length of one lap / one way [m]").greater_than(20.0);
    f.add("laps", &T::laps, "generated: laps (loop, figure_eight) or round trips (out_and_back)")
        .range(1, 100);
    f.add("speed", &T::speed, "generated: driving speed, sets timestamps [m/s]").greater_than(0.0);
    f.add("poses_file", &T::poses_file,
          "file source: KITTI 3x4 cam0 poses, one per line (e.g. "
          "../shared/data/trajectories/kitti_00_poses.txt)");
    f.add("times_file", &T::times_file, "file source: seconds per pose line; empty = 10 Hz");
    f.add_enum("spacing", &T::spacing,
               {{"distance", sim::FrameSpacing::kDistance}, {"time", sim::FrameSpacing::kTime}},
               "frame spacing by travelled distance or by time");
    f.add("frame_distance", &T::frame_distance, "spacing distance: metres between frames [m]")
        .greater_than(0.0);
    f.add("frame_interval", &T::frame_interval, "spacing time: seconds between frames [s]")
        .greater_than(0.0);
    f.add("max_frames", &T::max_frames, "frames per session at most; 0 = all").min(0);
    f.check(
        "poses_file",
        [](const T& t) {
          return t.source != sim::TrajectorySource::kFile || !t.poses_file.empty();
        },
        "a poses file when source is 'file'");
  }
};

template <>
struct SchemaOf<sim::SensorNoiseConfig> {
  static void describe(Fields<sim::SensorNoiseConfig>& f) {
    using T = sim::SensorNoiseConfig;
    f.add("mount_height", &T::mount_height, "optical centre above the ground [m]").range(0.2, 5.0);
    f.add("range_noise", &T::range_noise, "standard deviation of the range error [m]")
        .range(0.0, 1.0);
    f.add("dropout", &T::dropout, "probability that a return is lost (grows with range)")
        .range(0.0, 0.9);
    f.add("sweep_period", &T::sweep_period, "one revolution, sets per-point time [s]")
        .greater_than(0.0);
    f.add("surface_relief", &T::surface_relief,
          "move returns by the relief of the surfaces hit (asphalt 0.5 cm, facades 3 cm, grass "
          "4 cm); false keeps the analytic surfaces exact");
  }
};

template <>
struct SchemaOf<sim::SessionConfig> {
  static void describe(Fields<sim::SessionConfig>& f) {
    using T = sim::SessionConfig;
    f.add("name", &T::name,
          "sequence name (KITTI: e.g. '00'; NCLT: a date folder such as '2012-01-15')")
        .non_empty();
    f.add("reverse", &T::reverse, "drive the trajectory backwards");
    f.add("lateral_offset", &T::lateral_offset,
          "extra offset to the left of the right-hand lane in the direction of travel [m] "
          "(forward: 3.5 = the opposite lane; reverse: 0 = the opposite lane, 3.5 = the forward "
          "sessions' line)")
        .range(-10.0, 10.0);
    f.add("change", &T::change, "amount of change w.r.t. the base world, 0 (none) .. 1 (heavy)")
        .range(0.0, 1.0);
    f.add("parked", &T::parked, "change moves/removes parked cars and movable goods");
    f.add("vegetation", &T::vegetation, "change grows/thins tree crowns (season)");
    f.add("construction", &T::construction, "change removes buildings/racks and adds construction");
    f.add("dynamic_density", &T::dynamic_density,
          "moving pedestrians and vehicles per 100 m of road")
        .range(0.0, 50.0);
  }
};

template <>
struct SchemaOf<sim::SimulationConfig> {
  static void describe(Fields<sim::SimulationConfig>& f) {
    using T = sim::SimulationConfig;
    f.add_enum(
        "world", &T::world,
        {{"outdoor", sim::WorldPreset::kOutdoor}, {"warehouse", sim::WorldPreset::kWarehouse}},
        "world preset: streets with buildings, trees, cars; or a warehouse hall with a yard");
    // Every format but rosbag: the simulator writes folders of scan files, not recordings.
    auto written_formats = data::dataset_format_names().pairs();
    written_formats.erase(std::remove_if(written_formats.begin(), written_formats.end(),
                                         [](const auto& entry) {
                                           return entry.second == data::DatasetFormat::kRosbag;
                                         }),
                          written_formats.end());
    f.add_enum("format", &T::format, written_formats, "native dataset layout written under root");
    f.add("root", &T::root, "dataset root folder written by `lidarpr simulate`").non_empty();
    f.add("sensor", &T::sensor,
          fmt::format("sensor model: {}", fmt::join(data::sensor_model_names(), ", ")))
        .non_empty();
    f.add("threads", &T::threads, "worker threads; 0 = all hardware threads").range(0, 256);
    f.add("road_width", &T::road_width, "road width outdoors, aisle width in the warehouse [m]")
        .range(3.0, 20.0);
    f.add("block_variety", &T::block_variety,
          "street-block templates; fewer = more look-alike places")
        .range(1, 1000);
    f.add("trajectory", &T::trajectory, "the path driven");
    f.add("noise", &T::noise, "sensor mounting and measurement errors");
    f.add("sessions", &T::sessions, "traversals of the world, each written as one sequence")
        .non_empty();
    f.check(
        "sessions",
        [](const T& t) {
          std::set<std::string> names;
          for (const auto& s : t.sessions) {
            if (!names.insert(s.name).second) return false;
          }
          return true;
        },
        "distinct session names");
  }
};

}  // namespace lidarpr::config
