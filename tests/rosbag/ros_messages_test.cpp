// The message decoders on messages built here field by field after the definitions in
// ROS's common_interfaces (the recordings' tests decode what ROS's own writer and the
// independent Python writers wrote): both serialisations, CDR's alignment and byte order,
// every layout check, and the scan a PointCloud2 of each driver's fields gives.
#include "rosbag/ros_messages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "data/point_cloud2_scan.h"

namespace lidarpr::rosbag {
namespace {

/// Serialises fields as ROS 1 (packed little-endian) or CDR (aligned, either byte order).
class Writer {
 public:
  explicit Writer(Encoding encoding, bool big_endian = false)
      : encoding_(encoding), big_endian_(big_endian) {
    if (encoding == Encoding::kCdr) {
      bytes_ = {0x00, static_cast<std::uint8_t>(big_endian ? 0x00 : 0x01), 0x00, 0x00};
    }
  }
  template <typename T>
  Writer& put(T value) {
    if (encoding_ == Encoding::kCdr) {
      while ((bytes_.size() - 4) % sizeof(T) != 0) bytes_.push_back(0);
    }
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (big_endian_) {
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    }
    bytes_.insert(bytes_.end(), raw, raw + sizeof(T));
    return *this;
  }
  Writer& string(const std::string& text) {
    const bool cdr = encoding_ == Encoding::kCdr;
    put(static_cast<std::uint32_t>(text.size() + (cdr ? 1 : 0)));
    bytes_.insert(bytes_.end(), text.begin(), text.end());
    if (cdr) bytes_.push_back(0);
    return *this;
  }
  Writer& header(std::int64_t stamp_ns, const std::string& frame) {
    if (encoding_ == Encoding::kRos1) put<std::uint32_t>(7);  // seq
    put(static_cast<std::uint32_t>(stamp_ns / 1'000'000'000));
    put(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
    return string(frame);
  }
  Writer& raw(const std::vector<std::uint8_t>& data) {
    bytes_.insert(bytes_.end(), data.begin(), data.end());
    return *this;
  }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  Encoding encoding() const { return encoding_; }

 private:
  Encoding encoding_;
  bool big_endian_;
  std::vector<std::uint8_t> bytes_;
};

struct Field {
  std::string name;
  std::uint32_t offset;
  std::uint8_t datatype;
};

/// A PointCloud2 message: `data` already laid out in the cloud's byte order.
std::vector<std::uint8_t> cloud_message(Writer writer, std::uint32_t height, std::uint32_t width,
                                        const std::vector<Field>& fields, bool is_bigendian,
                                        std::uint32_t point_step, std::uint32_t row_step,
                                        const std::vector<std::uint8_t>& data, bool dense = true) {
  writer.header(1'317'646'000'103'735'900, "velodyne").put(height).put(width);
  writer.put(static_cast<std::uint32_t>(fields.size()));
  for (const auto& field : fields) {
    writer.string(field.name).put(field.offset).put(field.datatype).put<std::uint32_t>(1);
  }
  writer.put(static_cast<std::uint8_t>(is_bigendian)).put(point_step).put(row_step);
  writer.put(static_cast<std::uint32_t>(data.size())).raw(data);
  writer.put(static_cast<std::uint8_t>(dense));
  return writer.bytes();
}

template <typename T>
void store(std::vector<std::uint8_t>& data, std::size_t at, T value, bool big_endian = false) {
  unsigned char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  }
  std::memcpy(data.data() + at, raw, sizeof(T));
}

const std::vector<Field> kXyzi{{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}, {"intensity", 12, 7}};

std::vector<std::uint8_t> xyzi_data(const std::vector<float>& values, bool big_endian = false) {
  std::vector<std::uint8_t> data(values.size() * 4);
  for (std::size_t i = 0; i < values.size(); ++i) store(data, 4 * i, values[i], big_endian);
  return data;
}

std::string error_of(const std::function<void()>& body) {
  try {
    body();
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(RosMessages, APointCloud2ReadsAlikeInRos1AndInCdrOfEitherByteOrder) {
  const std::vector<float> values{1, 2, 3, 0.5f, -4, 5.5f, 6, 0.25f};
  for (const auto& writer :
       {Writer(Encoding::kRos1), Writer(Encoding::kCdr, false), Writer(Encoding::kCdr, true)}) {
    const auto bytes = cloud_message(writer, 1, 2, kXyzi, false, 16, 32, xyzi_data(values));
    const auto cloud = parse_point_cloud2(bytes.data(), bytes.size(), writer.encoding());
    EXPECT_EQ(cloud.header.stamp_ns, 1'317'646'000'103'735'900);
    EXPECT_EQ(cloud.header.frame_id, "velodyne");
    EXPECT_EQ(cloud.points(), 2u);
    ASSERT_EQ(cloud.fields.size(), 4u);
    EXPECT_EQ(cloud.fields[3].name, "intensity");
    EXPECT_EQ(cloud.fields[3].offset, 12u);
    ASSERT_EQ(cloud.data_size, 32u);
    const data::Scan scan = data::scan_of_point_cloud2(cloud, "message.bin");
    ASSERT_EQ(scan.size(), 2u);
    EXPECT_EQ(std::memcmp(scan.points.data(), values.data(), 32), 0);
    EXPECT_EQ(parse_header(bytes.data(), bytes.size(), writer.encoding(), "x").frame_id,
              "velodyne");
  }
}

TEST(RosMessages, EveryDriversFieldsBecomeAScan) {
  // Two rows of two points, 40-byte points, rows padded to 96 bytes: float64 x, y, z,
  // uint16 reflectivity, uint8 ring, uint32 t (ns); big-endian data.
  const std::vector<Field> fields{{"x", 0, 8},     {"y", 8, 8},
                                  {"z", 16, 8},    {"reflectivity", 24, 4},
                                  {"ring", 26, 2}, {"t", 28, 6}};
  std::vector<std::uint8_t> data(2 * 96);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double xs[4] = {1.5, nan, 3.25, -7.0};
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t at = (i / 2) * 96 + (i % 2) * 40;
    store(data, at, xs[i], true);
    store(data, at + 8, 2.0 * static_cast<double>(i), true);
    store(data, at + 16, -1.0, true);
    store(data, at + 24, static_cast<std::uint16_t>(1000 + i), true);
    store(data, at + 26, static_cast<std::uint8_t>(60 + i), true);
    store(data, at + 28, static_cast<std::uint32_t>(25'000'000 * i), true);
  }
  const auto bytes = cloud_message(Writer(Encoding::kCdr), 2, 2, fields, true, 40, 96, data, false);
  data::ScanReadStats stats;
  const data::Scan scan = data::scan_of_point_cloud2(
      parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kCdr), "message.bin", &stats);
  ASSERT_EQ(scan.size(), 3u) << "the NaN point of a non-dense cloud is dropped";
  EXPECT_EQ(stats.records, 4u);
  EXPECT_EQ(stats.dropped_non_finite, 1u);
  EXPECT_FLOAT_EQ(scan.points[1].x, 3.25f);
  EXPECT_FLOAT_EQ(scan.points[1].y, 4.0f);
  EXPECT_FLOAT_EQ(scan.points[2].intensity, 1003.0f) << "reflectivity stands in for intensity";
  EXPECT_EQ(scan.ring, (std::vector<std::uint16_t>{60, 62, 63}));
  EXPECT_FLOAT_EQ(scan.time[2], 0.075f) << "Ouster's t counts ns from the stamp";
}

TEST(RosMessages, PointTimesFollowEachDriversUnit) {
  const std::int64_t stamp_ns = 1'317'646'000'103'735'900;
  const auto time_of = [&](const std::string& name, std::uint8_t datatype, auto value) {
    std::vector<std::uint8_t> data(24);
    store(data, 0, 1.0f);
    store(data, 4, 2.0f);
    store(data, 8, 3.0f);
    store(data, 16, value);
    Writer writer(Encoding::kRos1);
    const auto bytes =
        cloud_message(writer, 1, 1, {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}, {name, 16, datatype}},
                      false, 24, 24, data);
    return data::scan_of_point_cloud2(
               parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1), "message.bin")
        .time.at(0);
  };
  EXPECT_FLOAT_EQ(time_of("time", 7, 0.0625f), 0.0625f) << "Velodyne: float seconds";
  EXPECT_FLOAT_EQ(time_of("t", 6, std::uint32_t{50'000'000}), 0.05f) << "Ouster: uint32 ns";
  // Hesai: float64 absolute seconds; Livox: float64 absolute nanoseconds.
  EXPECT_NEAR(time_of("timestamp", 8, static_cast<double>(stamp_ns) * 1e-9 + 0.04), 0.04, 1e-6);
  EXPECT_NEAR(time_of("timestamp", 8, static_cast<double>(stamp_ns + 30'000'000)), 0.03, 1e-6);
}

TEST(RosMessages, ALayoutThatDoesNotFitIsRefusedNamingTheField) {
  const auto data = xyzi_data({1, 2, 3, 4});
  const Writer ros1(Encoding::kRos1);
  auto bytes =
      cloud_message(ros1, 1, 1, {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}, {"intensity", 14, 7}},
                    false, 16, 16, data);
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1);
            }).find("field 'intensity' (offset 14, 1 x 4 bytes) overruns the point_step of 16"),
            std::string::npos);
  bytes = cloud_message(ros1, 1, 1, {{"x", 0, 9}}, false, 16, 16, data);
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1);
            }).find("datatype 9"),
            std::string::npos);
  bytes = cloud_message(ros1, 1, 2, kXyzi, false, 16, 16, xyzi_data({1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1);
            }).find("row_step"),
            std::string::npos);
  bytes = cloud_message(ros1, 2, 1, kXyzi, false, 16, 16, data);
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1);
            }).find("need 32"),
            std::string::npos);
  bytes = cloud_message(ros1, 1, 1, {{"y", 4, 7}, {"z", 8, 7}}, false, 16, 16, data);
  const auto cloud = parse_point_cloud2(bytes.data(), bytes.size(), Encoding::kRos1);
  EXPECT_NE(error_of([&] { data::scan_of_point_cloud2(cloud, "message.bin"); }).find("no x field"),
            std::string::npos);
}

TEST(RosMessages, LengthsBeyondTheMessageAreRefusedBeforeAllocating) {
  const auto good =
      cloud_message(Writer(Encoding::kCdr), 1, 1, kXyzi, false, 16, 16, xyzi_data({1, 2, 3, 4}));
  // The frame_id's length (after the 4-byte encapsulation and the 8-byte stamp) made huge.
  auto hostile = good;
  store(hostile, 12, std::uint32_t{0xfffffff0});
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(hostile.data(), hostile.size(), Encoding::kCdr);
            }).find("header.frame_id"),
            std::string::npos);
  // The fields' count made huge: refused from the bytes left, not allocated.
  hostile = good;
  store(hostile, 4 + 8 + 4 + 9 + 3 + 8, std::uint32_t{0x7fffffff});
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(hostile.data(), hostile.size(), Encoding::kCdr);
            }).find("'fields'"),
            std::string::npos);
  // Cut anywhere, the message is refused, never read past its end.
  for (std::size_t size = 0; size < good.size(); ++size) {
    EXPECT_THROW(parse_point_cloud2(good.data(), size, Encoding::kCdr), Error) << size << " bytes";
  }
  EXPECT_NE(error_of([&] {
              parse_point_cloud2(good.data(), good.size(), Encoding::kOther);
            }).find("neither ros1 nor cdr"),
            std::string::npos);
  std::vector<std::uint8_t> parameter_list = good;
  parameter_list[1] = 0x03;  // PL_CDR_LE
  EXPECT_THROW(parse_point_cloud2(parameter_list.data(), parameter_list.size(), Encoding::kCdr),
               Error);
}

Writer pose_message(Encoding encoding, const std::string& child, const double (&pose)[7]) {
  Writer writer(encoding);
  writer.header(2'000'000'123, "odom").string(child);
  for (const double value : pose) writer.put(value);
  return writer;
}

TEST(RosMessages, PosesOfOdometryPoseStampedAndTf) {
  const double half = std::sqrt(0.5);
  const double pose[7] = {1, 2, 3, 0, 0, half, half};  // 90 degrees about z
  for (const Encoding encoding : {Encoding::kRos1, Encoding::kCdr}) {
    const auto odometry = pose_message(encoding, "base_link", pose);
    const auto transforms = parse_transforms(odometry.bytes().data(), odometry.bytes().size(),
                                             encoding, "nav_msgs/msg/Odometry");
    ASSERT_EQ(transforms.size(), 1u);
    EXPECT_EQ(transforms[0].stamp_ns, 2'000'000'123);
    EXPECT_EQ(transforms[0].parent, "odom");
    EXPECT_EQ(transforms[0].child, "base_link");
    EXPECT_NEAR(
        (transforms[0].transform * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(1, 3, 3)).norm(), 0,
        1e-12);

    Writer stamped(encoding);
    stamped.header(5, "map");
    for (const double value : pose) stamped.put(value);
    const auto one = parse_transforms(stamped.bytes().data(), stamped.bytes().size(), encoding,
                                      "geometry_msgs/PoseStamped");
    EXPECT_EQ(one.at(0).parent, "map");
    EXPECT_EQ(one.at(0).child, "");

    Writer tf(encoding);
    tf.put<std::uint32_t>(2);
    for (const char* child : {"base_link", "velodyne"}) {
      tf.header(9, "odom").string(child);
      for (const double value : pose) tf.put(value);
    }
    const auto both =
        parse_transforms(tf.bytes().data(), tf.bytes().size(), encoding, "tf2_msgs/TFMessage");
    ASSERT_EQ(both.size(), 2u);
    EXPECT_EQ(both[1].child, "velodyne");
  }
  const double zero_rotation[7] = {1, 2, 3, 0, 0, 0, 0};
  const auto unset = pose_message(Encoding::kRos1, "base_link", zero_rotation);
  EXPECT_NE(error_of([&] {
              parse_transforms(unset.bytes().data(), unset.bytes().size(), Encoding::kRos1,
                               "nav_msgs/Odometry");
            }).find("not a rotation"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              parse_transforms(unset.bytes().data(), unset.bytes().size(), Encoding::kRos1,
                               "sensor_msgs/Imu");
            }).find("not a pose message"),
            std::string::npos);
}

TEST(RosMessages, TypeNamesOfBothRosVersionsAgree) {
  EXPECT_EQ(message_type_name("sensor_msgs/msg/PointCloud2"), "sensor_msgs/PointCloud2");
  EXPECT_EQ(message_type_name("sensor_msgs/PointCloud2"), "sensor_msgs/PointCloud2");
  EXPECT_EQ(message_type_name("msg/Weird"), "msg/Weird");
}

}  // namespace
}  // namespace lidarpr::rosbag
