#pragma once
/// \file
/// YAML binding of the data module's DatasetConfig (section `dataset`).

#include <cmath>

#include "config/schema.h"
#include "data/dataset_config.h"
#include "data/sensor_model.h"

namespace lidarpr::config {

template <>
struct SchemaOf<data::SensorConfig> {
  static void describe(Fields<data::SensorConfig>& f) {
    f.add("model", &data::SensorConfig::model,
          "beam table preset: hdl64e (paper, linspace(2,-24.8,64)), hdl64e_fov (+3/-25), hdl32e, "
          "vlp16, xt32, xt32m2x; empty = the dataset's own sensor")
        .check(
            [](const std::string& name) {
              return name.empty() || data::is_sensor_model_name(name);
            },
            "empty or one of " + fmt::format("{}", fmt::join(data::sensor_model_names(), ", ")));
    f.add("elevations_deg", &data::SensorConfig::elevations_deg,
          "custom beam table [deg] by laser id; overrides model")
        .range(-90.0, 90.0);
    f.add("fov_up_deg", &data::SensorConfig::fov_up_deg,
          "custom uniform table: highest beam [deg] (with fov_down_deg and rings)")
        .range(-90.0, 90.0);
    f.add("fov_down_deg", &data::SensorConfig::fov_down_deg,
          "custom uniform table: lowest beam [deg]")
        .range(-90.0, 90.0);
    f.add("rings", &data::SensorConfig::rings, "custom uniform table: number of beams; 0 = unset")
        .range(0, 1024);
    f.add("max_range", &data::SensorConfig::max_range, "overrides the model's maximum range [m]")
        .greater_than(0.0);
    f.add("min_range", &data::SensorConfig::min_range, "overrides the model's minimum range [m]")
        .min(0.0);
    f.check(
        "fov_up_deg",
        [](const data::SensorConfig& s) {
          const bool any = s.fov_up_deg || s.fov_down_deg || s.rings > 0;
          return !any ||
                 (s.fov_up_deg && s.fov_down_deg && s.rings > 0 && *s.fov_up_deg > *s.fov_down_deg);
        },
        "fov_up_deg, fov_down_deg and rings given together, with fov_up_deg > fov_down_deg");
    f.check(
        "elevations_deg",
        [](const data::SensorConfig& s) {
          return s.elevations_deg.empty() || (!s.fov_up_deg && s.rings == 0);
        },
        "either elevations_deg or fov_up_deg/fov_down_deg/rings, not both");
    f.check(
        "min_range",
        [](const data::SensorConfig& s) {
          return !s.min_range || !s.max_range || *s.min_range < *s.max_range;
        },
        "min_range below max_range");
  }
};

template <>
struct SchemaOf<data::FrameSelectionConfig> {
  static void describe(Fields<data::FrameSelectionConfig>& f) {
    f.add("first", &data::FrameSelectionConfig::first, "first frame id kept (inclusive)").min(0);
    f.add("last", &data::FrameSelectionConfig::last,
          "last frame id kept (inclusive); null = to the end");
    f.add("every", &data::FrameSelectionConfig::every,
          "keep every k-th frame of the range (the paper keeps every 2nd NCLT frame)")
        .min(1);
    f.add("min_distance_m", &data::FrameSelectionConfig::min_distance_m,
          "keep a frame only when >= this far [m] from the last kept one; 0 = off; needs poses")
        .min(0.0);
    f.check(
        "last", [](const data::FrameSelectionConfig& s) { return !s.last || *s.last >= s.first; },
        "a frame id >= first");
  }
};

template <>
struct SchemaOf<data::GenericConfig> {
  static void describe(Fields<data::GenericConfig>& f) {
    f.add_enum(
        "scan_format", &data::GenericConfig::scan_format, data::scan_format_names().pairs(),
        "scan files: pcd (fields x y z [intensity] [ring] [time]) or bin (KITTI 4 x float32)");
    f.add("scans", &data::GenericConfig::scans, "scan folder, relative to <root>/<sequence>")
        .non_empty();
    f.add_enum("pose_format", &data::GenericConfig::pose_format, data::pose_format_names().pairs(),
               "pose file: tum (t x y z qx qy qz qw), kitti (3x4 row-major) or none; one line per "
               "scan, in scan order");
    f.add("poses", &data::GenericConfig::poses, "pose file, relative to <root>/<sequence>");
    f.add("frame_period_s", &data::GenericConfig::frame_period_s,
          "frame period [s] for timestamps when the pose file has no times (kitti, none)")
        .greater_than(0.0);
  }
};

template <>
struct SchemaOf<data::HeliprConfig> {
  static void describe(Fields<data::HeliprConfig>& f) {
    f.add("sensor", &data::HeliprConfig::sensor,
          "LiDAR folder: Velodyne (VLP-16, 22-byte records) or Ouster (26-byte records)")
        .one_of({"Velodyne", "Ouster"});
  }
};

template <>
struct SchemaOf<data::RosbagTopics> {
  static void describe(Fields<data::RosbagTopics>& f) {
    f.add("points", &data::RosbagTopics::points,
          "sensor_msgs/PointCloud2 topic; empty = the recording's only PointCloud2 topic");
    f.add("poses", &data::RosbagTopics::poses,
          "pose topic: nav_msgs/Odometry, geometry_msgs/PoseStamped or PoseWithCovarianceStamped, "
          "or tf2_msgs/TFMessage (/tf); empty = no poses");
    f.add("tf_static", &data::RosbagTopics::tf_static,
          "static transforms read with a TFMessage pose topic (absent from the recording = none)");
  }
};

template <>
struct SchemaOf<data::RosbagConfig> {
  static void describe(Fields<data::RosbagConfig>& f) {
    f.add("world_frame", &data::RosbagConfig::world_frame,
          "tf poses: the fixed frame; empty = the root of the tf tree above base_frame");
    f.add("base_frame", &data::RosbagConfig::base_frame,
          "tf poses: the frame whose pose the chain gives; empty = each cloud's header.frame_id");
    f.add("sensor_to_base", &data::RosbagConfig::sensor_to_base,
          "the sensor's pose in the frame the poses give: [x, y, z, qx, qy, qz, qw]; empty = "
          "identity");
    f.check(
        "sensor_to_base",
        [](const data::RosbagConfig& r) {
          if (r.sensor_to_base.empty()) return true;
          if (r.sensor_to_base.size() != 7) return false;
          double norm = 0;
          for (std::size_t i = 3; i < 7; ++i) norm += r.sensor_to_base[i] * r.sensor_to_base[i];
          return std::abs(std::sqrt(norm) - 1.0) < 1e-3;
        },
        "7 numbers x, y, z, qx, qy, qz, qw with a unit quaternion");
  }
};

template <>
struct SchemaOf<data::RevisitCriteria> {
  static void describe(Fields<data::RevisitCriteria>& f) {
    f.add("distance_m", &data::RevisitCriteria::distance_m,
          "positives are database frames closer than this [m] (paper: tau = 5)")
        .greater_than(0.0);
    f.add("planar", &data::RevisitCriteria::planar, "distance in x, y only (2-D)");
    f.add("exclude_frames", &data::RevisitCriteria::exclude_frames,
          "same sequence: frames at most this many frame ids apart are not revisits")
        .min(0);
    f.add("exclude_seconds", &data::RevisitCriteria::exclude_seconds,
          "same sequence: frames at most this many seconds apart are not revisits [s]")
        .min(0.0);
  }
};

template <>
struct SchemaOf<data::DatasetConfig> {
  static void describe(Fields<data::DatasetConfig>& f) {
    f.add_enum("format", &data::DatasetConfig::format, data::dataset_format_names().pairs(),
               "dataset layout (see docs: KITTI odometry, NCLT, HeLiPR, generic PCD/bin + poses, "
               "rosbag: ROS 1 bag, MCAP or ROS 2 bag)");
    f.add("root", &data::DatasetConfig::root, "dataset root folder");
    f.add("sequences", &data::DatasetConfig::sequences,
          "sequence names: KITTI \"00\", NCLT dates \"2012-01-15\", HeLiPR \"Roundabout01\", "
          "generic sub-folders, rosbag recordings (a file or ROS 2 bag folder under root, the "
          "extension optional)");
    f.add("sensor", &data::DatasetConfig::sensor, "sensor model (beam table, range limits)");
    f.add("selection", &data::DatasetConfig::selection,
          "frame selection: range, then stride, then travelled distance");
    f.add_enum("nclt_axes", &data::DatasetConfig::nclt_axes, data::nclt_axes_names().pairs(),
               "NCLT point axes: paper = (x,-y,-z) as the paper's code; upright = paper with the "
               "origin at the optical centre (z - 1.03 m); raw = as stored (z toward the ground)");
    f.add("helipr", &data::DatasetConfig::helipr, "HeLiPR options");
    f.add("generic", &data::DatasetConfig::generic, "generic / warehouse layout options");
    f.add("topics", &data::DatasetConfig::topics, "rosbag: the topics scans and poses come from");
    f.add("rosbag", &data::DatasetConfig::rosbag, "rosbag: how the poses become the sensor's");
    f.add("ground_truth", &data::DatasetConfig::ground_truth,
          "revisit definition: distance threshold and temporal exclusion");
  }
};

}  // namespace lidarpr::config
