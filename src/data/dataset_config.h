#pragma once
/// \file
/// Configuration of the scan source (YAML section `dataset`): which dataset, which
/// sequences, which sensor model, which frames, and when two frames are a revisit.
/// Plain structs with defaults; the YAML binding is config/schemas/data_schema.h.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/enum_names.h"
#include "data/revisit_criteria.h"

namespace lidarpr::data {

enum class DatasetFormat {
  kKitti,   ///< <root>/sequences/XX/{velodyne/*.bin,calib.txt,times.txt}, <root>/poses/XX.txt
  kNclt,    ///< <root>/<date>/velodyne_sync/<utime>.bin, <root>/ground_truth/groundtruth_<date>.csv
  kHelipr,  ///< <root>/<Seq>/LiDAR/<Sensor>/<t_ns>.bin, <root>/<Seq>/LiDAR_GT/<Sensor>_gt.txt
  kGeneric,  ///< <root>/<sequence>/<scans>/*.{pcd,bin} plus one pose file
  kRosbag,   ///< <root>/<sequence>[.bag|.mcap|.db3]: a ROS 1 bag, MCAP file or ROS 2 bag folder
};

/// The formats' names as the config and banks write them: "kitti", "nclt", "helipr",
/// "generic", "rosbag".
inline const EnumNames<DatasetFormat>& dataset_format_names() {
  static const EnumNames<DatasetFormat> names{{DatasetFormat::kKitti, "kitti"},
                                              {DatasetFormat::kNclt, "nclt"},
                                              {DatasetFormat::kHelipr, "helipr"},
                                              {DatasetFormat::kGeneric, "generic"},
                                              {DatasetFormat::kRosbag, "rosbag"}};
  return names;
}

/// How NCLT scans are turned into points. The HDL-32E on the NCLT Segway is mounted upside
/// down: the file's +z points to the ground, and the beam table (dataset-formats.md) holds
/// about an optical centre 1.03 m from the file origin along the spin axis (z = -1.03 m
/// in file coordinates; checked on the shared sample scan).
enum class NcltAxes {
  kPaper,    ///< (x, -y, -z), as the paper's released code reads them: z up, file origin
  kUpright,  ///< (x, -y, -z - 1.03): z up and origin at the optical centre, so a point's
             ///< elevation is exactly its beam's (the negated HDL-32E table)
  kRaw,      ///< (x, y, z) as stored: z toward the ground
};

/// The axes' names as the config writes them: "paper", "upright", "raw".
inline const EnumNames<NcltAxes>& nclt_axes_names() {
  static const EnumNames<NcltAxes> names{
      {NcltAxes::kPaper, "paper"}, {NcltAxes::kUpright, "upright"}, {NcltAxes::kRaw, "raw"}};
  return names;
}

/// The sensor model of a dataset. Default: the format's own sensor (KITTI hdl64e, NCLT
/// hdl32e, HeLiPR Velodyne vlp16); the generic format needs `model` or a custom table.
struct SensorConfig {
  /// Preset name (hdl64e, hdl64e_fov, hdl32e, vlp16, xt32, xt32m2x); empty = the
  /// dataset's default, or the custom table below.
  std::string model;
  /// Custom beam table [deg] by laser id; overrides `model`.
  std::vector<double> elevations_deg;
  /// Custom uniform table: highest beam [deg]; needs fov_down_deg and rings.
  std::optional<double> fov_up_deg;
  /// Custom uniform table: lowest beam [deg].
  std::optional<double> fov_down_deg;
  /// Custom uniform table: number of beams; 0 = unset.
  int rings = 0;
  /// Overrides the model's maximum range [m].
  std::optional<double> max_range;
  /// Overrides the model's minimum range [m].
  std::optional<double> min_range;
};

/// Which frames of a sequence are used, applied in this order: range, stride, distance.
struct FrameSelectionConfig {
  /// First frame id kept (inclusive).
  std::int64_t first = 0;
  /// Last frame id kept (inclusive); unset = to the end.
  std::optional<std::int64_t> last;
  /// Keep every k-th frame of the range (the paper keeps every 2nd NCLT frame).
  int every = 1;
  /// Keep a frame only when it is at least this far [m] (3-D) from the last kept one;
  /// 0 = off. Needs poses.
  double min_distance_m = 0.0;
};

enum class ScanFormat { kBin, kPcd };
inline const EnumNames<ScanFormat>& scan_format_names() {
  static const EnumNames<ScanFormat> names{{ScanFormat::kPcd, "pcd"}, {ScanFormat::kBin, "bin"}};
  return names;
}

enum class PoseFormat {
  kTum,    ///< `t x y z qx qy qz qw` per line (t in seconds)
  kKitti,  ///< 12 numbers per line, 3x4 row-major T_world_sensor
  kNone,   ///< no poses: the sequence can be described and exported, not evaluated
};
inline const EnumNames<PoseFormat>& pose_format_names() {
  static const EnumNames<PoseFormat> names{
      {PoseFormat::kTum, "tum"}, {PoseFormat::kKitti, "kitti"}, {PoseFormat::kNone, "none"}};
  return names;
}

/// The generic / warehouse layout: <root>/<sequence>/<scans>/ holds one file per frame
/// (sorted by name, natural order), and <root>/<sequence>/<poses> one pose per scan in
/// the same order.
struct GenericConfig {
  ScanFormat scan_format = ScanFormat::kPcd;
  std::string scans = "scans";  ///< Scan folder, relative to <root>/<sequence>
  PoseFormat pose_format = PoseFormat::kTum;
  std::string poses = "poses.txt";  ///< Pose file, relative to <root>/<sequence>
  /// Frame period [s] giving timestamps (i * period) when poses carry no time (kitti, none).
  double frame_period_s = 0.1;
};

/// HeLiPR options.
struct HeliprConfig {
  /// LiDAR folder: Velodyne (VLP-16, 22-byte records) or Ouster (26-byte records).
  std::string sensor = "Velodyne";
};

/// The topics of a recording (dataset.format rosbag) a sequence is read from.
struct RosbagTopics {
  /// sensor_msgs/PointCloud2 topic; empty = the recording's only PointCloud2 topic.
  std::string points;
  /// The poses: nav_msgs/Odometry, geometry_msgs/PoseStamped or PoseWithCovarianceStamped,
  /// or tf2_msgs/TFMessage (/tf, with tf_static); empty = no poses (as pose_format none).
  std::string poses;
  /// Static transforms, read with a TFMessage pose topic; a recording without it has none.
  std::string tf_static = "/tf_static";
};

/// How a recording's poses become the sensor's (dataset.format rosbag).
struct RosbagConfig {
  /// TF poses: the fixed frame poses are expressed in; empty = the root of the tf tree
  /// above base_frame (usually map or odom).
  std::string world_frame;
  /// TF poses: the frame whose pose the chain gives; empty = each cloud's header.frame_id.
  std::string base_frame;
  /// The sensor's pose in the frame the poses give (Odometry's child_frame_id, a
  /// PoseStamped's body, base_frame): x, y, z [m], qx, qy, qz, qw; empty = identity (the
  /// poses are the sensor's).
  std::vector<double> sensor_to_base;
};

struct DatasetConfig {
  DatasetFormat format = DatasetFormat::kKitti;
  /// Dataset root folder (see DatasetFormat for the layout below it).
  std::string root;
  /// Sequence names: KITTI "00".."21", NCLT dates "2012-01-15", HeLiPR "Roundabout01",
  /// generic sub-folder names.
  std::vector<std::string> sequences;
  SensorConfig sensor;
  FrameSelectionConfig selection;
  NcltAxes nclt_axes = NcltAxes::kPaper;
  HeliprConfig helipr;
  GenericConfig generic;
  RosbagTopics topics;
  RosbagConfig rosbag;
  /// Revisit (positive) definition used by `dataset info` and the evaluation.
  RevisitCriteria ground_truth;
};

}  // namespace lidarpr::data
