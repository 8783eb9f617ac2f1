#pragma once
/// \file
/// A scan of a sensor_msgs/PointCloud2, whatever fields its driver writes: which field is
/// what, per driver (docs/dataset-formats.md, "ROS bags"), and the conversion of any
/// numeric type and byte order into data::Scan.

#include <filesystem>

#include "data/scan.h"
#include "data/scan_readers.h"
#include "rosbag/ros_messages.h"

namespace lidarpr::data {

/// The scan of `cloud` (rosbag::parse_point_cloud2 has checked its layout):
/// - x, y, z required, float32 or float64 (any numeric type is converted);
/// - intensity from `intensity`, else `reflectivity`, else `i`, any numeric type, as
///   written (not rescaled); 0 without one;
/// - ring from `ring` (Velodyne, Ouster, Hesai) or `line` (Livox), an integer type below
///   65536;
/// - per-point time, as seconds from header.stamp: `t` integer ns from the stamp (Ouster),
///   `time` float seconds from the stamp (Velodyne; as integer: ns), `timestamp` float64
///   absolute (Hesai seconds; Livox nanoseconds, told apart by magnitude: above 1e14 is ns)
///   or, as an integer, ns from the stamp;
/// - points with a NaN or infinite coordinate dropped and counted in `stats` (non-dense
///   clouds pad with them; drop_non_finite_points), padding bytes of point_step and row_step
///   skipped, organised clouds read row by row.
/// Throws lidarpr::Error naming the field for a cloud without x, y or z, or with a ring
/// value that is negative or too large, and naming `recording` for a cloud without a finite
/// point.
Scan scan_of_point_cloud2(const rosbag::PointCloud2& cloud, const std::filesystem::path& recording,
                          ScanReadStats* stats = nullptr);

}  // namespace lidarpr::data
