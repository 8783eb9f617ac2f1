#include "data/point_cloud2_scan.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <optional>

#include "core/error.h"

namespace lidarpr::data {
namespace {

using rosbag::PointCloud2;
using rosbag::PointField;
using rosbag::PointFieldType;

/// Reads one value of a field as a double, in the cloud's byte order.
class FieldValue {
 public:
  FieldValue(const PointField& field, bool big_endian)
      : offset_(field.offset),
        type_(static_cast<PointFieldType>(field.datatype)),
        swap_(big_endian),
        is_integer_(type_ != PointFieldType::kFloat32 && type_ != PointFieldType::kFloat64) {}

  double operator()(const std::uint8_t* point) const {
    const std::uint8_t* at = point + offset_;
    switch (type_) {
      case PointFieldType::kInt8:
        return load<std::int8_t>(at);
      case PointFieldType::kUint8:
        return load<std::uint8_t>(at);
      case PointFieldType::kInt16:
        return load<std::int16_t>(at);
      case PointFieldType::kUint16:
        return load<std::uint16_t>(at);
      case PointFieldType::kInt32:
        return load<std::int32_t>(at);
      case PointFieldType::kUint32:
        return load<std::uint32_t>(at);
      case PointFieldType::kFloat32:
        return load<float>(at);
      case PointFieldType::kFloat64:
        return load<double>(at);
    }
    return 0;  // parse_point_cloud2 refused other datatypes
  }

  bool is_integer() const { return is_integer_; }
  PointFieldType type() const { return type_; }

 private:
  template <typename T>
  T load(const std::uint8_t* at) const {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, at, sizeof(T));
    if (swap_) {
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    }
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
  }

  std::uint32_t offset_;
  PointFieldType type_;
  bool swap_;
  bool is_integer_;
};

std::optional<FieldValue> find_field(const PointCloud2& cloud,
                                     std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (const PointField* field = cloud.field(name)) return FieldValue(*field, cloud.is_bigendian);
  }
  return std::nullopt;
}

/// How a driver's per-point time field becomes seconds from the header's stamp.
enum class TimeRule { kNanosecondsFromStamp, kSecondsFromStamp, kAbsoluteSeconds, kAbsoluteAuto };

struct PointTime {
  FieldValue value;
  TimeRule rule;
};

std::optional<PointTime> find_time(const PointCloud2& cloud) {
  if (const auto t = find_field(cloud, {"t"})) {
    return PointTime{
        *t, t->is_integer() ? TimeRule::kNanosecondsFromStamp : TimeRule::kSecondsFromStamp};
  }
  if (const auto time = find_field(cloud, {"time"})) {
    return PointTime{
        *time, time->is_integer() ? TimeRule::kNanosecondsFromStamp : TimeRule::kSecondsFromStamp};
  }
  if (const auto stamp = find_field(cloud, {"timestamp"})) {
    if (stamp->is_integer()) return PointTime{*stamp, TimeRule::kNanosecondsFromStamp};
    return PointTime{*stamp, stamp->type() == PointFieldType::kFloat64
                                 ? TimeRule::kAbsoluteAuto
                                 : TimeRule::kAbsoluteSeconds};
  }
  return std::nullopt;
}

/// Above this a float64 `timestamp` counts nanoseconds (Livox: ~1.7e18), below it seconds
/// (Hesai: ~1.7e9).
constexpr double kNanosecondTimestampAbove = 1e14;

float seconds_from_stamp(const PointTime& time, double value, std::int64_t stamp_ns) {
  switch (time.rule) {
    case TimeRule::kNanosecondsFromStamp:
      return static_cast<float>(value * 1e-9);
    case TimeRule::kSecondsFromStamp:
      return static_cast<float>(value);
    case TimeRule::kAbsoluteSeconds:
      return static_cast<float>(value - static_cast<double>(stamp_ns) * 1e-9);
    case TimeRule::kAbsoluteAuto:
      if (value > kNanosecondTimestampAbove) {
        return static_cast<float>((value - static_cast<double>(stamp_ns)) * 1e-9);
      }
      // Seconds: subtract the stamp's whole seconds first, so the double keeps the fraction.
      {
        const auto whole = static_cast<double>(stamp_ns / 1'000'000'000);
        const double fraction = static_cast<double>(stamp_ns % 1'000'000'000) * 1e-9;
        return static_cast<float>((value - whole) - fraction);
      }
  }
  return 0;
}

/// KITTI-like records (x, y, z, intensity float32 at 0, 4, 8, 12 in this machine's byte
/// order): copied as they are, the common case of a driver and of converted datasets.
bool is_packed_xyzi(const PointCloud2& cloud) {
  const char* names[] = {"x", "y", "z", "intensity"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    const PointField* field = cloud.field(names[i]);
    if (field == nullptr || field->offset != 4 * i ||
        field->datatype != static_cast<std::uint8_t>(PointFieldType::kFloat32)) {
      return false;
    }
  }
  return !cloud.is_bigendian && cloud.point_step == sizeof(Point);
}

}  // namespace

Scan scan_of_point_cloud2(const PointCloud2& cloud, const std::filesystem::path& recording,
                          ScanReadStats* stats) {
  const auto x = find_field(cloud, {"x"});
  const auto y = find_field(cloud, {"y"});
  const auto z = find_field(cloud, {"z"});
  if (!x || !y || !z) {
    std::vector<std::string> names;
    for (const PointField& field : cloud.fields) names.push_back(field.name);
    fail("sensor_msgs/PointCloud2 has no {} field (its fields: {}); a scan needs x, y and z",
         !x ? "x" : (!y ? "y" : "z"),
         names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", ")));
  }
  const auto intensity = find_field(cloud, {"intensity", "reflectivity", "i"});
  const auto ring = find_field(cloud, {"ring", "line"});
  const auto time = find_time(cloud);
  if (ring && !ring->is_integer())
    fail("sensor_msgs/PointCloud2 field 'ring' is not an integer type");

  Scan scan;
  const std::size_t count = cloud.points();
  scan.points.resize(count);
  if (ring) scan.ring.resize(count);
  if (time) scan.time.resize(count);
  const bool packed = is_packed_xyzi(cloud);
  std::size_t kept = 0;
  for (std::uint32_t row = 0; row < cloud.height; ++row) {
    const std::uint8_t* row_start = cloud.data + std::size_t{row} * cloud.row_step;
    if (packed && cloud.row_step == std::size_t{cloud.width} * cloud.point_step) {
      std::memcpy(scan.points.data() + kept, row_start, std::size_t{cloud.width} * sizeof(Point));
      kept += cloud.width;
      continue;
    }
    for (std::uint32_t column = 0; column < cloud.width; ++column) {
      const std::uint8_t* point = row_start + std::size_t{column} * cloud.point_step;
      Point& out = scan.points[kept];
      out.x = static_cast<float>((*x)(point));
      out.y = static_cast<float>((*y)(point));
      out.z = static_cast<float>((*z)(point));
      out.intensity = intensity ? static_cast<float>((*intensity)(point)) : 0.0f;
      if (ring) {
        const double value = (*ring)(point);
        if (value < 0 || value > 65535) {
          fail("sensor_msgs/PointCloud2 point {} has ring {}, outside 0..65535",
               std::size_t{row} * cloud.width + column, value);
        }
        scan.ring[kept] = static_cast<std::uint16_t>(value);
      }
      if (time)
        scan.time[kept] = seconds_from_stamp(*time, time->value(point), cloud.header.stamp_ns);
      ++kept;
    }
  }
  scan.points.resize(kept);
  if (ring) scan.ring.resize(kept);
  if (time) scan.time.resize(kept);
  if (stats) stats->records += count;
  drop_non_finite_points(scan, recording, stats);
  return scan;
}

}  // namespace lidarpr::data
