// dataset.format rosbag end to end on recordings lidarpr did not write: the 34 real KITTI
// 00 scans put into a ROS 1 bag by ROS's own writer (python3-rosbag), into MCAP and ROS 2
// .db3 files by independent writers from the specifications (tests/rosbag/*.py), read back
// as a sequence. The expectation comes from the KITTI files themselves
// (kitti_expectation.h): the points bit for bit, the stamps, the Velodyne's poses.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/error.h"
#include "data/open_sequence.h"
#include "rosbag/kitti_expectation.h"
#include "rosbag/recording_fixture.h"
#include "support/test_support.h"

namespace lidarpr::data {
namespace {

using testing::kitti_frames;
using testing::written_recording;

/// How far a pose read from a message may be from KITTI's matrix: the rotation's
/// deviation from orthonormal in KITTI's text (~1e-9) after a quaternion round trip.
constexpr double kPoseTolerance = 1e-6;

struct Written {
  std::string writer;
  std::string arguments;
  std::string file_name;
};

DatasetConfig bag_config(const std::filesystem::path& recording, const std::string& poses) {
  DatasetConfig config;
  config.format = DatasetFormat::kRosbag;
  config.root = recording.parent_path().string();
  config.sensor.model = "hdl64e";
  config.topics.points = "/points";
  config.topics.poses = poses;
  return config;
}

double pose_difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

/// Opens `written` as a sequence and checks it against the KITTI files: every frame's
/// stamp, every scan's records bit for bit, every pose to `pose_tolerance` (KITTI's pose
/// matrices are orthonormal to about 1e-9 only; a quaternion in a message is exactly so).
void expect_kitti_sequence(const Written& written, const std::string& poses,
                           double pose_tolerance) {
  std::string why;
  const auto recording =
      written_recording(written.writer, written.arguments, written.file_name, why);
  ASSERT_TRUE(recording) << why;  // the caller skipped where no recording can be written
  const auto expected = kitti_frames(*testing::shared_dir());
  const auto sequence =
      open_sequence(bag_config(*recording, poses), recording->filename().string());
  ASSERT_EQ(sequence->size(), expected.size()) << written.writer << " " << written.arguments;
  ASSERT_TRUE(sequence->has_poses());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& frame = sequence->frame(i);
    EXPECT_EQ(frame.timestamp_s, static_cast<double>(expected[i].stamp_ns) * 1e-9) << i;
    EXPECT_LE(pose_difference(frame.T_world_sensor, expected[i].T_world_velo), pose_tolerance)
        << written.arguments << " frame " << i << "\n"
        << frame.T_world_sensor.matrix() << "\n"
        << expected[i].T_world_velo.matrix();
    const Scan scan = sequence->load_scan(i);
    ASSERT_EQ(scan.size() * 4, expected[i].records.size()) << i;
    EXPECT_EQ(std::memcmp(scan.points.data(), expected[i].records.data(),
                          expected[i].records.size() * sizeof(float)),
              0)
        << written.arguments << ": the points of frame " << i << " differ from the KITTI file's";
  }
}

bool can_write(const std::string& writer, std::string& why) {
  const auto reason = testing::why_not_writable(writer);
  if (reason) why = *reason;
  return !reason;
}

TEST(RosbagSequence, ARos1BagOfTheKittiScansReadsBackAsTheKittiFolder) {
  std::string why;
  if (!can_write("write_ros1_bag.py", why)) LIDARPR_SKIP() << why;
  expect_kitti_sequence(
      {"write_ros1_bag.py", "--compression lz4 --layout xyzi --poses odom", "odom.bag"}, "/odom",
      kPoseTolerance);
  // Through tf: odom -> base_link (dynamic) and base_link -> velodyne (/tf_static).
  expect_kitti_sequence(
      {"write_ros1_bag.py", "--compression bz2 --layout xyzi --poses tf", "tf.bag"}, "/tf",
      kPoseTolerance);
}

TEST(RosbagSequence, AnMcapFileOfTheKittiScansReadsBackAsTheKittiFolder) {
  std::string why;
  if (!can_write("write_mcap.py", why)) LIDARPR_SKIP() << why;
  expect_kitti_sequence(
      {"write_mcap.py", "--compression zstd --layout xyzi --poses pose", "pose.mcap"}, "/pose",
      kPoseTolerance);
  expect_kitti_sequence(
      {"write_mcap.py", "--compression lz4 --no-summary --encoding ros1 --layout xyzi --poses tf",
       "tf.mcap"},
      "/tf", kPoseTolerance);
}

TEST(RosbagSequence, ARos2BagOfTheKittiScansReadsBackAsTheKittiFolder) {
  std::string why;
  if (!can_write("write_db3.py", why)) LIDARPR_SKIP() << why;
  expect_kitti_sequence({"write_db3.py", "--layout xyzi --poses pose_cov --endian big", "big.db3"},
                        "/pose_cov", kPoseTolerance);
  expect_kitti_sequence({"write_db3.py", "--layout xyzi --poses odom --folder", "split_bag"},
                        "/odom", kPoseTolerance);
}

/// The scan `layout` (kitti_source.py's LAYOUTS) must read back as, from the KITTI records:
/// the points, ring i % 64 and each driver's per-point time of the azimuth fraction.
void expect_layout(const Scan& scan, const testing::KittiFrame& frame, const std::string& layout) {
  const std::size_t n = frame.records.size() / 4;
  ASSERT_EQ(scan.size(), n) << layout;
  const bool has_ring =
      layout == "ouster" || layout == "velodyne" || layout == "hesai" || layout == "livox";
  const bool has_time =
      layout == "ouster" || layout == "velodyne" || layout == "hesai" || layout == "livox";
  EXPECT_EQ(scan.has_ring(), has_ring) << layout;
  EXPECT_EQ(scan.has_time(), has_time) << layout;
  for (std::size_t i = 0; i < n; ++i) {
    const float* record = &frame.records[4 * i];
    const Point& p = scan.points[i];
    ASSERT_TRUE(p.x == record[0] && p.y == record[1] && p.z == record[2])
        << layout << " point " << i;
    const float intensity =
        layout == "xyz64" ? static_cast<float>(std::round(static_cast<double>(record[3]) * 65535))
                          : record[3];
    ASSERT_EQ(p.intensity, intensity) << layout << " point " << i;
    if (has_ring) {
      ASSERT_EQ(scan.ring[i], i % 64) << layout << " point " << i;
    }
    if (has_time) {
      double fraction = std::atan2(-static_cast<double>(record[1]), static_cast<double>(record[0]));
      fraction = std::fmod(fraction + 2 * M_PI, 2 * M_PI) / (2 * M_PI);
      // Absolute stamps in a float64 resolve 0.24 us (Hesai's seconds) and 0.26 us (Livox's
      // nanoseconds) at 2011's epoch; the relative ones are float32 or integer ns.
      const bool absolute = layout == "hesai" || layout == "livox";
      ASSERT_NEAR(scan.time[i], fraction * 0.1, absolute ? 1e-6 : 1e-7) << layout << " point " << i;
    }
  }
}

TEST(RosbagSequence, EachDriversFieldLayoutGivesTheSameScan) {
  std::string why;
  if (!can_write("write_ros1_bag.py", why) || !can_write("write_db3.py", why))
    LIDARPR_SKIP() << why;
  const auto expected = kitti_frames(*testing::shared_dir(), 2);
  for (const std::string layout :
       {"xyzi", "ouster", "velodyne", "hesai", "livox", "xyz64", "xyzi_be"}) {
    for (const Written& written :
         {Written{"write_ros1_bag.py", "--limit 2 --poses odom --layout " + layout,
                  layout + ".bag"},
          Written{"write_db3.py", "--limit 2 --poses odom --layout " + layout, layout + ".db3"}}) {
      const auto recording =
          written_recording(written.writer, written.arguments, written.file_name, why);
      ASSERT_TRUE(recording) << why;
      const auto sequence = open_sequence(bag_config(*recording, "/odom"), written.file_name);
      ASSERT_EQ(sequence->size(), 2u);
      for (std::size_t i = 0; i < 2; ++i) {
        ScanReadStats stats;
        const Scan scan = sequence->load_scan(i, &stats);
        expect_layout(scan, expected[i], layout);
        // The organised Ouster cloud pads its last row with NaN points (is_dense false).
        EXPECT_EQ(stats.dropped_non_finite, layout == "ouster" ? stats.records - scan.size() : 0u);
      }
    }
  }
}

/// T_base_velo of the writers' --poses tf (kitti_source.py): 0.8 m ahead, 1.7 m up, yaw 2 deg.
Eigen::Isometry3d writers_base_velo() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.8, 0.0, 1.7);
  return T;
}

std::vector<double> as_key(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  return {
      T.translation().x(), T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

// base_frame ends the tf chain at another frame than the clouds', sensor_to_base puts the
// sensor on it, and world_frame names the fixed frame: each moves the poses as stated.
TEST(RosbagSequence, TheFramesAndTheExtrinsicMoveThePosesAsStated) {
  std::string why;
  if (!can_write("write_ros1_bag.py", why)) LIDARPR_SKIP() << why;
  const auto tf_bag =
      written_recording("write_ros1_bag.py", "--limit 3 --poses tf", "tf3.bag", why);
  const auto odom_bag =
      written_recording("write_ros1_bag.py", "--limit 3 --poses odom", "odom3.bag", why);
  ASSERT_TRUE(tf_bag && odom_bag) << why;
  const auto expected = kitti_frames(*testing::shared_dir(), 3);
  const Eigen::Isometry3d base_velo = writers_base_velo();
  const auto poses_of = [](const DatasetConfig& config, const std::string& name) {
    std::vector<Eigen::Isometry3d> poses;
    const auto sequence = open_sequence(config, name);
    for (const auto& frame : sequence->frames()) poses.push_back(frame.T_world_sensor);
    return poses;
  };

  auto config = bag_config(*tf_bag, "/tf");
  config.rosbag.base_frame = "base_link";  // the chain stops at the base: odom -> base_link
  auto poses = poses_of(config, "tf3.bag");
  ASSERT_EQ(poses.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(pose_difference(poses[i], expected[i].T_world_velo * base_velo.inverse()),
              kPoseTolerance)
        << i;
  }
  config.rosbag.sensor_to_base = as_key(base_velo);  // and the extrinsic puts the LiDAR back on it
  config.rosbag.world_frame = "odom";
  poses = poses_of(config, "tf3.bag");
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(pose_difference(poses[i], expected[i].T_world_velo), kPoseTolerance) << i;
  }
  config.rosbag.world_frame = "map";
  try {
    open_sequence(config, "tf3.bag");
    ADD_FAILURE() << "a world frame the tf tree does not have";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("no transform reaches frame 'map'"), std::string::npos)
        << error.what();
  }

  // Odometry gives the velodyne frame's pose: an extrinsic X makes it pose * X.
  config = bag_config(*odom_bag, "/odom");
  Eigen::Isometry3d extrinsic = Eigen::Isometry3d::Identity();
  extrinsic.linear() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  extrinsic.translation() = Eigen::Vector3d(-0.2, 0.5, 1.1);
  config.rosbag.sensor_to_base = as_key(extrinsic);
  poses = poses_of(config, "odom3.bag");
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(pose_difference(poses[i], expected[i].T_world_velo * extrinsic), kPoseTolerance) << i;
  }
}

TEST(RosbagSequence, WhatIsMissingOrWrongIsNamed) {
  std::string why;
  if (!can_write("write_ros1_bag.py", why)) LIDARPR_SKIP() << why;
  const auto recording = written_recording(
      "write_ros1_bag.py", "--limit 3 --poses odom --layout xyzi", "three.bag", why);
  ASSERT_TRUE(recording) << why;
  const auto message_of = [&](DatasetConfig config, const std::string& name) -> std::string {
    try {
      open_sequence(config, name);
    } catch (const Error& error) {
      return error.what();
    }
    return "(opened)";
  };
  auto config = bag_config(*recording, "/odom");
  EXPECT_EQ(open_sequence(config, "three")->size(), 3u) << "the extension may be left out";
  config.topics.points = "/lidar";
  EXPECT_NE(message_of(config, "three.bag").find("has no topic '/lidar'; its topics: "),
            std::string::npos);
  config.topics.points = "/odom";
  EXPECT_NE(message_of(config, "three.bag")
                .find("a nav_msgs/Odometry topic, not a sensor_msgs/PointCloud2"),
            std::string::npos);
  config = bag_config(*recording, "/points");
  EXPECT_NE(message_of(config, "three.bag").find("poses are read from nav_msgs/Odometry"),
            std::string::npos);
  config = bag_config(*recording, "/odom");
  EXPECT_NE(message_of(config, "four").find("recording 'four' not found"), std::string::npos);
  config.topics.points = "";  // the only PointCloud2 topic
  config.topics.poses = "";
  const auto without_poses = open_sequence(config, "three.bag");
  EXPECT_FALSE(without_poses->has_poses());
  EXPECT_THROW(without_poses->require_poses("evaluation"), Error);
}

}  // namespace
}  // namespace lidarpr::data
