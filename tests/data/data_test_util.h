#pragma once
// Writers of tiny dataset files for the data module's tests (every format, also corrupt).

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "data/scan.h"
#include "support/test_support.h"

namespace lidarpr::data::testing {

inline std::string bytes_of(const void* data, std::size_t size) {
  return std::string(static_cast<const char*>(data), size);
}

template <typename T>
void append(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

inline std::string kitti_bytes(const std::vector<Point>& points) {
  return bytes_of(points.data(), points.size() * sizeof(Point));
}

/// One NCLT record from metric values (inverse of raw * 0.005 - 100).
inline void append_nclt(std::string& out, double x, double y, double z, std::uint8_t intensity,
                        std::uint8_t laser) {
  auto raw = [](double v) { return static_cast<std::uint16_t>((v + 100.0) / 0.005 + 0.5); };
  append(out, raw(x));
  append(out, raw(y));
  append(out, raw(z));
  append(out, intensity);
  append(out, laser);
}

inline void append_helipr_velodyne(std::string& out, const Point& p, std::uint16_t ring,
                                   float time) {
  append(out, p.x);
  append(out, p.y);
  append(out, p.z);
  append(out, p.intensity);
  append(out, ring);
  append(out, time);
}

inline void append_helipr_ouster(std::string& out, const Point& p, std::uint32_t t_ns,
                                 std::uint16_t reflectivity, std::uint16_t ring,
                                 std::uint16_t ambient) {
  append(out, p.x);
  append(out, p.y);
  append(out, p.z);
  append(out, p.intensity);
  append(out, t_ns);
  append(out, reflectivity);
  append(out, ring);
  append(out, ambient);
}

/// A 3x4 row-major line of `pose`.
inline std::string kitti_pose_line(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  std::string line;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) line += fmt::format("{}{:.12e}", line.empty() ? "" : " ", m(r, c));
  }
  return line + "\n";
}

inline std::string tum_line(double t, const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Eigen::Vector3d p = pose.translation();
  return fmt::format("{:.9f} {:.9f} {:.9f} {:.9f} {:.12f} {:.12f} {:.12f} {:.12f}\n", t, p.x(),
                     p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

inline Eigen::Isometry3d make_pose(double x, double y, double z, double yaw_rad) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

/// Simple points: a ring of `n` points at radius r, height z.
inline std::vector<Point> ring_points(std::size_t n, float r = 10.0f, float z = -1.0f) {
  std::vector<Point> points(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float a = static_cast<float>(i) * 6.2831853f / static_cast<float>(n);
    points[i] = {r * std::cos(a), r * std::sin(a), z,
                 static_cast<float>(i) / static_cast<float>(n)};
  }
  return points;
}

/// An ascii PCD with the given fields ("x y z intensity") and rows.
inline std::string ascii_pcd(const std::string& fields,
                             const std::vector<std::vector<float>>& rows) {
  std::size_t count = 1;
  for (char c : fields) count += c == ' ';
  std::string sizes, types, counts;
  for (std::size_t i = 0; i < count; ++i) {
    sizes += i ? " 4" : "4";
    types += i ? " F" : "F";
    counts += i ? " 1" : "1";
  }
  std::string out = fmt::format(
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT "
      "{}\n"
      "WIDTH {}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA ascii\n",
      fields, sizes, types, counts, rows.size(), rows.size());
  for (const auto& row : rows) {
    std::string line;
    for (float v : row) line += fmt::format("{}{}", line.empty() ? "" : " ", v);
    out += line + "\n";
  }
  return out;
}

}  // namespace lidarpr::data::testing
