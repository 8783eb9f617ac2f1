#include "rosbag/ros_messages.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"
#include "rosbag/message_reader.h"

namespace lidarpr::rosbag {
namespace {

constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;

MessageHeader read_header(MessageReader& reader) {
  MessageHeader header;
  std::int64_t seconds = 0;
  if (reader.encoding() == Encoding::kRos1) {
    reader.u32("header.seq");
    seconds = reader.u32("header.stamp.sec");
  } else {
    seconds = reader.i32("header.stamp.sec");
  }
  const std::uint32_t nanoseconds = reader.u32("header.stamp.nsec");
  if (nanoseconds >= kNanosecondsPerSecond) {
    reader.refuse("header.stamp.nsec", fmt::format("{} is not below 1e9", nanoseconds));
  }
  header.stamp_ns = seconds * kNanosecondsPerSecond + nanoseconds;
  header.frame_id = reader.string("header.frame_id");
  return header;
}

/// geometry_msgs/Point + Quaternion (Pose), or Vector3 + Quaternion (Transform): seven
/// float64 values, the quaternion checked and normalised.
Eigen::Isometry3d read_rigid(MessageReader& reader, const char* translation_field,
                             const char* rotation_field) {
  double values[7];
  for (double& value : values) value = reader.f64(translation_field);
  for (const double value : values) {
    if (!std::isfinite(value)) reader.refuse(translation_field, "holds a NaN or infinite value");
  }
  Eigen::Quaterniond rotation(values[6], values[3], values[4], values[5]);
  const double norm = rotation.norm();
  if (std::abs(norm - 1.0) > 1e-3) {
    reader.refuse(
        rotation_field,
        fmt::format("the quaternion ({}, {}, {}, {}) has norm {:.6g}, not 1: not a rotation",
                    values[3], values[4], values[5], values[6], norm));
  }
  rotation.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(values[0], values[1], values[2]);
  return pose;
}

void check_layout(const PointCloud2& cloud, const MessageReader& reader) {
  for (const PointField& field : cloud.fields) {
    const std::size_t bytes = point_field_bytes(field.datatype);
    if (bytes == 0) {
      reader.refuse("fields", fmt::format("field '{}' has datatype {}, which PointField does not "
                                          "define (1 int8 ... 8 float64)",
                                          field.name, field.datatype));
    }
    const std::uint64_t end = std::uint64_t{field.offset} +
                              std::uint64_t{bytes} * std::max<std::uint32_t>(field.count, 1);
    if (end > cloud.point_step) {
      reader.refuse("fields",
                    fmt::format("field '{}' (offset {}, {} x {} bytes) overruns the "
                                "point_step of {} bytes",
                                field.name, field.offset, field.count, bytes, cloud.point_step));
    }
  }
  if (cloud.points() == 0) return;
  if (std::uint64_t{cloud.width} * cloud.point_step > cloud.row_step) {
    reader.refuse("row_step", fmt::format("{} is less than width {} x point_step {}",
                                          cloud.row_step, cloud.width, cloud.point_step));
  }
  const std::uint64_t needed = std::uint64_t{cloud.height - 1} * cloud.row_step +
                               std::uint64_t{cloud.width} * cloud.point_step;
  if (cloud.data_size < needed) {
    reader.refuse("data", fmt::format("{} bytes, but {} rows of row_step {} (width {}, point_step "
                                      "{}) need {}",
                                      cloud.data_size, cloud.height, cloud.row_step, cloud.width,
                                      cloud.point_step, needed));
  }
}

}  // namespace

std::size_t point_field_bytes(std::uint8_t datatype) {
  switch (static_cast<PointFieldType>(datatype)) {
    case PointFieldType::kInt8:
    case PointFieldType::kUint8:
      return 1;
    case PointFieldType::kInt16:
    case PointFieldType::kUint16:
      return 2;
    case PointFieldType::kInt32:
    case PointFieldType::kUint32:
    case PointFieldType::kFloat32:
      return 4;
    case PointFieldType::kFloat64:
      return 8;
  }
  return 0;
}

const PointField* PointCloud2::field(std::string_view name) const {
  for (const PointField& candidate : fields) {
    if (candidate.name == name) return &candidate;
  }
  return nullptr;
}

PointCloud2 parse_point_cloud2(const std::uint8_t* bytes, std::size_t size, Encoding encoding) {
  MessageReader reader(bytes, size, encoding, "sensor_msgs/PointCloud2");
  PointCloud2 cloud;
  cloud.header = read_header(reader);
  cloud.height = reader.u32("height");
  cloud.width = reader.u32("width");
  // A PointField takes at least 13 bytes (an empty name's length, offset, datatype, count).
  const std::uint32_t field_count = reader.sequence_length("fields", 13);
  cloud.fields.resize(field_count);
  for (PointField& field : cloud.fields) {
    field.name = reader.string("fields.name");
    field.offset = reader.u32("fields.offset");
    field.datatype = reader.u8("fields.datatype");
    field.count = reader.u32("fields.count");
  }
  cloud.is_bigendian = reader.boolean("is_bigendian");
  cloud.point_step = reader.u32("point_step");
  cloud.row_step = reader.u32("row_step");
  cloud.data_size = reader.sequence_length("data", 1);
  cloud.data = reader.bytes(cloud.data_size, "data");
  cloud.is_dense = reader.boolean("is_dense");
  check_layout(cloud, reader);
  return cloud;
}

MessageHeader parse_header(const std::uint8_t* bytes, std::size_t size, Encoding encoding,
                           std::string_view type) {
  MessageReader reader(bytes, size, encoding, type);
  return read_header(reader);
}

const std::vector<std::string>& pose_message_types() {
  static const std::vector<std::string> types{"nav_msgs/Odometry", "geometry_msgs/PoseStamped",
                                              "geometry_msgs/PoseWithCovarianceStamped",
                                              "tf2_msgs/TFMessage"};
  return types;
}

std::vector<StampedTransform> parse_transforms(const std::uint8_t* bytes, std::size_t size,
                                               Encoding encoding, std::string_view type) {
  const std::string name = message_type_name(type);
  MessageReader reader(bytes, size, encoding, name);
  std::vector<StampedTransform> transforms;
  if (name == "tf2_msgs/TFMessage") {
    // A TransformStamped takes at least 64 bytes (a header, a name, seven float64).
    const std::uint32_t count = reader.sequence_length("transforms", 64);
    transforms.resize(count);
    for (StampedTransform& transform : transforms) {
      const MessageHeader header = read_header(reader);
      transform.stamp_ns = header.stamp_ns;
      transform.parent = header.frame_id;
      transform.child = reader.string("transforms.child_frame_id");
      transform.transform =
          read_rigid(reader, "transforms.transform.translation", "transforms.transform.rotation");
    }
    return transforms;
  }
  StampedTransform transform;
  const MessageHeader header = read_header(reader);
  transform.stamp_ns = header.stamp_ns;
  transform.parent = header.frame_id;
  if (name == "nav_msgs/Odometry") {
    transform.child = reader.string("child_frame_id");
    transform.transform = read_rigid(reader, "pose.pose.position", "pose.pose.orientation");
  } else if (name == "geometry_msgs/PoseStamped") {
    transform.transform = read_rigid(reader, "pose.position", "pose.orientation");
  } else if (name == "geometry_msgs/PoseWithCovarianceStamped") {
    transform.transform = read_rigid(reader, "pose.pose.position", "pose.pose.orientation");
  } else {
    fail("{} is not a pose message: poses are read from {}", name,
         fmt::join(pose_message_types(), ", "));
  }
  transforms.push_back(std::move(transform));
  return transforms;
}

}  // namespace lidarpr::rosbag
