#include "sim/dataset_writer.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/run_directory.h"

namespace lidarpr::sim {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

// 3x4 row-major, full double precision (KITTI's own files use %e).
std::string pose_line(const Eigen::Isometry3d& T) {
  std::string line;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c)
      line += fmt::format("{}{:.12e}", line.empty() ? "" : " ", T.matrix()(r, c));
  }
  return line + "\n";
}

Eigen::Isometry3d rx_pi() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  return T;
}

class KittiWriter : public DatasetWriter {
 public:
  explicit KittiWriter(fs::path root) : root_(std::move(root)) {}
  void begin_sequence(const std::string& name, std::size_t) override {
    check_path_component(name, "KITTI sequence name");
    name_ = name;
    fs::create_directories(root_ / "sequences" / name / "velodyne");
    fs::create_directories(root_ / "poses");
  }
  fs::path scan_path(std::size_t frame, double) const override {
    return root_ / "sequences" / name_ / "velodyne" / fmt::format("{:06d}.bin", frame);
  }
  void write_scan(std::size_t frame, double time, const data::Scan& scan) const override {
    write_kitti_scan(scan_path(frame, time), scan);
  }
  void end_sequence(const std::vector<FramePose>& frames) override {
    const Eigen::Isometry3d tr = kitti_tr_00_02();
    std::string poses, times;
    for (const auto& frame : frames) {
      poses += pose_line(tr * frame.T_world_sensor * tr.inverse());
      times += fmt::format("{:.6e}\n", frame.time);
    }
    atomic_write_file(root_ / "poses" / (name_ + ".txt"), poses);
    atomic_write_file(root_ / "sequences" / name_ / "times.txt", times);
    // KITTI 00's camera matrices (the simulator has no cameras; readers expect the lines).
    const std::string p0 =
        "7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 "
        "0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 "
        "0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00";
    std::string calib;
    for (int i = 0; i < 4; ++i) calib += fmt::format("P{}: {}\n", i, p0);
    std::string tr_line = pose_line(tr);
    calib += "Tr: " + tr_line;
    atomic_write_file(root_ / "sequences" / name_ / "calib.txt", calib);
  }

 private:
  fs::path root_;
  std::string name_;
};

class NcltWriter : public DatasetWriter {
 public:
  explicit NcltWriter(fs::path root) : root_(std::move(root)) {}
  void begin_sequence(const std::string& name, std::size_t index) override {
    check_path_component(name, "NCLT session (date) name");
    name_ = name;
    start_ = nclt_start_utime(index);
    fs::create_directories(root_ / name / "velodyne_sync");
    fs::create_directories(root_ / "ground_truth");
  }
  std::uint64_t utime(double time) const {
    return start_ + static_cast<std::uint64_t>(std::llround(time * 1e6));
  }
  fs::path scan_path(std::size_t, double time) const override {
    return root_ / name_ / "velodyne_sync" / fmt::format("{}.bin", utime(time));
  }
  void write_scan(std::size_t frame, double time, const data::Scan& scan) const override {
    write_nclt_scan(scan_path(frame, time), scan);
  }
  void end_sequence(const std::vector<FramePose>& frames) override {
    std::string csv;
    for (const auto& frame : frames) {
      const Eigen::Isometry3d body = nclt_body_pose(frame.T_world_sensor);
      const Eigen::Matrix3d& R = body.linear();
      // R = Rz(heading) * Ry(pitch) * Rx(roll).
      const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
      const double roll = std::atan2(R(2, 1), R(2, 2));
      const double heading = std::atan2(R(1, 0), R(0, 0));
      const Eigen::Vector3d t = body.translation();
      csv += fmt::format("{},{:.9f},{:.9f},{:.9f},{:.12f},{:.12f},{:.12f}\n", utime(frame.time),
                         t.x(), t.y(), t.z(), roll, pitch, heading);
    }
    atomic_write_file(root_ / "ground_truth" / fmt::format("groundtruth_{}.csv", name_), csv);
  }

 private:
  fs::path root_;
  std::string name_;
  std::uint64_t start_ = 0;
};

class HeliprWriter : public DatasetWriter {
 public:
  explicit HeliprWriter(fs::path root) : root_(std::move(root)) {}
  void begin_sequence(const std::string& name, std::size_t index) override {
    check_path_component(name, "HeLiPR sequence name");
    name_ = name;
    start_ = helipr_start_ns(index);
    fs::create_directories(root_ / name / "LiDAR" / "Velodyne");
    fs::create_directories(root_ / name / "LiDAR_GT");
  }
  std::uint64_t stamp(double time) const {
    return start_ + static_cast<std::uint64_t>(std::llround(time * 1e9));
  }
  fs::path scan_path(std::size_t, double time) const override {
    return root_ / name_ / "LiDAR" / "Velodyne" / fmt::format("{}.bin", stamp(time));
  }
  void write_scan(std::size_t frame, double time, const data::Scan& scan) const override {
    write_helipr_scan(scan_path(frame, time), scan);
  }
  void end_sequence(const std::vector<FramePose>& frames) override {
    std::string gt;
    for (const auto& frame : frames) {
      const Eigen::Quaterniond q(frame.T_world_sensor.linear());
      const Eigen::Vector3d t = frame.T_world_sensor.translation();
      gt += fmt::format("{} {:.9f} {:.9f} {:.9f} {:.12f} {:.12f} {:.12f} {:.12f}\n",
                        stamp(frame.time), t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    }
    atomic_write_file(root_ / name_ / "LiDAR_GT" / "Velodyne_gt.txt", gt);
  }

 private:
  fs::path root_;
  std::string name_;
  std::uint64_t start_ = 0;
};

class GenericWriter : public DatasetWriter {
 public:
  explicit GenericWriter(fs::path root) : root_(std::move(root)) {}
  void begin_sequence(const std::string& name, std::size_t) override {
    check_path_component(name, "sequence name");
    name_ = name;
    fs::create_directories(root_ / name / "scans");
  }
  fs::path scan_path(std::size_t frame, double) const override {
    return root_ / name_ / "scans" / fmt::format("{:06d}.pcd", frame);
  }
  void write_scan(std::size_t frame, double time, const data::Scan& scan) const override {
    write_pcd_scan(scan_path(frame, time), scan);
  }
  void end_sequence(const std::vector<FramePose>& frames) override {
    std::string tum;
    for (const auto& frame : frames) {
      const Eigen::Quaterniond q(frame.T_world_sensor.linear());
      const Eigen::Vector3d t = frame.T_world_sensor.translation();
      tum += fmt::format("{:.6f} {:.9f} {:.9f} {:.9f} {:.12f} {:.12f} {:.12f} {:.12f}\n",
                         frame.time, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    }
    atomic_write_file(root_ / name_ / "poses.txt", tum);
  }

 private:
  fs::path root_;
  std::string name_;
};

template <typename Record, typename Fill>
void write_records(const fs::path& path, std::size_t count, Fill&& fill) {
  std::string bytes(count * sizeof(Record), '\0');
  for (std::size_t i = 0; i < count; ++i) {
    Record record = fill(i);
    std::memcpy(bytes.data() + i * sizeof(Record), &record, sizeof(Record));
  }
  atomic_write_file(path, bytes);
}

#pragma pack(push, 1)
struct NcltRecord {
  std::uint16_t x, y, z;
  std::uint8_t intensity, laser;
};
struct HeliprRecord {
  float x, y, z, intensity;
  std::uint16_t ring;
  float time;
};
#pragma pack(pop)
static_assert(sizeof(NcltRecord) == 8, "NCLT record is 8 bytes");
static_assert(sizeof(HeliprRecord) == 22, "HeLiPR Velodyne record is 22 bytes");

std::uint16_t nclt_raw(float value, const fs::path& path) {
  const double raw = std::round((static_cast<double>(value) + 100.0) / 0.005);
  if (raw < 0 || raw > 65535)
    fail("'{}': coordinate {} m is outside NCLT's +-100/+227 m range", path.string(), value);
  return static_cast<std::uint16_t>(raw);
}

}  // namespace

void write_kitti_scan(const fs::path& path, const data::Scan& scan) {
  atomic_write_file(path, std::string_view(reinterpret_cast<const char*>(scan.points.data()),
                                           scan.points.size() * sizeof(data::Point)));
}

void write_nclt_scan(const fs::path& path, const data::Scan& scan) {
  if (!scan.has_ring()) fail("'{}': NCLT records need a laser id per point", path.string());
  write_records<NcltRecord>(path, scan.size(), [&](std::size_t i) {
    const auto& p = scan.points[i];
    // As the real upside-down HDL-32E: file axes are (x, -y, -z) of the z-up sensor frame,
    // and the file origin sits kNcltOriginOffset from the optical centre along the spin axis.
    return NcltRecord{
        nclt_raw(p.x, path), nclt_raw(-p.y, path),
        nclt_raw(static_cast<float>(-p.z - kNcltOriginOffset), path),
        static_cast<std::uint8_t>(std::lround(std::clamp(p.intensity, 0.0f, 1.0f) * 255.0f)),
        static_cast<std::uint8_t>(scan.ring[i])};
  });
}

void write_helipr_scan(const fs::path& path, const data::Scan& scan) {
  if (!scan.has_ring() || !scan.has_time())
    fail("'{}': HeLiPR records need ring and time per point", path.string());
  write_records<HeliprRecord>(path, scan.size(), [&](std::size_t i) {
    const auto& p = scan.points[i];
    return HeliprRecord{p.x, p.y, p.z, p.intensity, scan.ring[i], scan.time[i]};
  });
}

Eigen::Isometry3d nclt_body_to_velodyne() {
  const double deg = kPi / 180.0;
  Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
  H.linear() = (Eigen::AngleAxisd(-90.703 * deg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(0.166 * deg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.807 * deg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  H.translation() = Eigen::Vector3d(0.002, -0.004, -0.957);
  return H;
}

Eigen::Isometry3d nclt_sensor_to_file() {
  Eigen::Isometry3d C = rx_pi();
  C.translate(Eigen::Vector3d(0, 0, kNcltOriginOffset));
  return C;
}

Eigen::Isometry3d nclt_body_pose(const Eigen::Isometry3d& T_world_sensor) {
  // T_ned_file = Rx(pi) * T_world_sensor * T_sensor_file; T_ned_body = T_ned_file * H^-1.
  return rx_pi() * T_world_sensor * nclt_sensor_to_file().inverse() *
         nclt_body_to_velodyne().inverse();
}

std::uint64_t nclt_start_utime(std::size_t index) {
  return 1326585600000000ULL +
         static_cast<std::uint64_t>(index) * 86400000000ULL;  // 2012-01-15, + 1 day each
}

std::uint64_t helipr_start_ns(std::size_t index) {
  return 1692000000000000000ULL + static_cast<std::uint64_t>(index) * 86400000000000ULL;
}

std::unique_ptr<DatasetWriter> make_dataset_writer(DatasetFormat format, const fs::path& root) {
  switch (format) {
    case DatasetFormat::kKitti:
      return std::make_unique<KittiWriter>(root);
    case DatasetFormat::kNclt:
      return std::make_unique<NcltWriter>(root);
    case DatasetFormat::kHelipr:
      return std::make_unique<HeliprWriter>(root);
    case DatasetFormat::kGeneric:
      return std::make_unique<GenericWriter>(root);
    case DatasetFormat::kRosbag:
      fail(
          "the simulator writes kitti, nclt, helipr or generic folders, not ROS bags "
          "(simulation.format)");
  }
  LIDARPR_CHECK(false, "unknown dataset format {}", static_cast<int>(format));
}

}  // namespace lidarpr::sim
