#pragma once
/// \file
/// The messages a LiDAR dataset is read from, decoded from either serialisation (ROS 1,
/// CDR) after their definitions in ROS's common_interfaces: sensor_msgs/PointCloud2 (its
/// structure; data/point_cloud2_scan.h makes a scan of it), and the poses of
/// nav_msgs/Odometry, geometry_msgs/PoseStamped, geometry_msgs/PoseWithCovarianceStamped
/// and tf2_msgs/TFMessage. Every decoder checks each length against the message's bytes
/// and throws lidarpr::Error naming the type and field; the caller adds the file, topic and
/// message index.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rosbag/recording.h"

namespace lidarpr::rosbag {

/// std_msgs/Header (ROS 1's seq is read and dropped: ROS 2 has none).
struct MessageHeader {
  std::int64_t stamp_ns = 0;  ///< header.stamp [ns since the UNIX epoch]
  std::string frame_id;
};

/// sensor_msgs/PointField's datatype values.
enum class PointFieldType : std::uint8_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kFloat32 = 7,
  kFloat64 = 8,
};

/// Bytes of one value of `datatype`; 0 for a value PointField does not define.
std::size_t point_field_bytes(std::uint8_t datatype);

struct PointField {
  std::string name;
  std::uint32_t offset = 0;  ///< from the start of the point
  std::uint8_t datatype = 0;
  std::uint32_t count = 1;  ///< values of the field per point
};

/// A decoded sensor_msgs/PointCloud2; `data` points into the message's bytes, which must
/// outlive it.
struct PointCloud2 {
  MessageHeader header;
  std::uint32_t height = 0;  ///< rows: 1 for an unorganised cloud
  std::uint32_t width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;  ///< of `data`'s values
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  const std::uint8_t* data = nullptr;
  std::size_t data_size = 0;
  bool is_dense = false;  ///< true: no NaN points

  std::size_t points() const { return std::size_t{height} * width; }
  /// The field called `name`, or nullptr.
  const PointField* field(std::string_view name) const;
};

/// Decodes a PointCloud2 and checks its layout: every field's values inside point_step
/// (a field that overruns it is refused naming the field), each datatype one PointField
/// defines, row_step at least width * point_step, and data holding height rows of
/// row_step bytes (the last row may stop after its last point).
PointCloud2 parse_point_cloud2(const std::uint8_t* bytes, std::size_t size, Encoding encoding);

/// The std_msgs/Header a message of any stamped type starts with (PointCloud2, Odometry,
/// PoseStamped, ...): what opening a recording reads of each cloud. `type` names it in
/// errors.
MessageHeader parse_header(const std::uint8_t* bytes, std::size_t size, Encoding encoding,
                           std::string_view type);

/// A pose a message carries: `child`'s pose in `parent` (T_parent_child) at `stamp_ns`.
struct StampedTransform {
  std::int64_t stamp_ns = 0;
  std::string parent;  ///< header.frame_id
  std::string child;   ///< child_frame_id; "" for PoseStamped and PoseWithCovarianceStamped
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
};

/// The message types poses are read from, as message_type_name() spells them.
const std::vector<std::string>& pose_message_types();

/// The transforms of one pose message of `type` (a pose_message_types() entry): one for
/// Odometry, PoseStamped and PoseWithCovarianceStamped, every TransformStamped of a
/// TFMessage. A quaternion is normalised when within 1e-3 of unit length, refused
/// otherwise (a zero quaternion is an unset pose, not a rotation); NaN or infinite values
/// are refused.
std::vector<StampedTransform> parse_transforms(const std::uint8_t* bytes, std::size_t size,
                                               Encoding encoding, std::string_view type);

}  // namespace lidarpr::rosbag
