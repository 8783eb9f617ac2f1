// TransformSeries and TfBuffer against closed forms: interpolation between two samples
// (translation linear, rotation about one axis by the angle's fraction), chains of static
// and dynamic edges composed as T_a_c = T_a_b * T_b_c, and the refusals tf2 makes.
#include "rosbag/tf_buffer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace lidarpr::rosbag {
namespace {

Eigen::Isometry3d pose(double x, double y, double z, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

StampedTransform edge(std::string parent, std::string child, std::int64_t stamp_ns,
                      const Eigen::Isometry3d& T) {
  StampedTransform transform;
  transform.parent = std::move(parent);
  transform.child = std::move(child);
  transform.stamp_ns = stamp_ns;
  transform.transform = T;
  return transform;
}

void expect_near(const Eigen::Isometry3d& actual, const Eigen::Isometry3d& expected) {
  EXPECT_LT((actual.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12)
      << "actual\n"
      << actual.matrix() << "\nexpected\n"
      << expected.matrix();
}

TEST(TransformSeries, InterpolatesLinearlyInTranslationAndByAngleInRotation) {
  TransformSeries series;
  series.add(1000, pose(0, 0, 0, 0));
  series.add(2000, pose(2, 4, -1, M_PI / 2));
  // A quarter of the way: a quarter of the translation, a quarter of the 90 degrees.
  expect_near(*series.at(1250), pose(0.5, 1, -0.25, M_PI / 8));
  expect_near(*series.at(2000), pose(2, 4, -1, M_PI / 2));
  EXPECT_FALSE(series.at(999)) << "tf does not extrapolate before the first sample";
  EXPECT_FALSE(series.at(2001)) << "nor after the last";
}

TEST(TransformSeries, TakesTheShorterArcAndTheLaterOfEqualStamps) {
  TransformSeries series;
  // +170 and -170 degrees are 20 degrees apart across 180: halfway is 180, not 0.
  series.add(0, pose(0, 0, 0, 170.0 * M_PI / 180));
  series.add(10, pose(0, 0, 0, -170.0 * M_PI / 180));
  series.add(10, pose(0, 0, 0, -170.0 * M_PI / 180));
  expect_near(*series.at(5), pose(0, 0, 0, M_PI));
  series.add(20, pose(1, 0, 0, 0));
  series.add(20, pose(3, 0, 0, 0));  // replaces the sample before it, as tf2 does
  EXPECT_NEAR(series.at(20)->translation().x(), 3.0, 1e-12);
  EXPECT_EQ(series.first(), 0);
  EXPECT_EQ(series.last(), 20);
  EXPECT_EQ(series.size(), 3u) << "five samples at three stamps";
}

TEST(TfBuffer, ComposesAChainOfStaticAndDynamicEdges) {
  TfBuffer tf;
  const Eigen::Isometry3d base_lidar = pose(0.8, 0, 1.7, 2.0 * M_PI / 180);
  tf.add(edge("map", "odom", 0, pose(10, 0, 0, M_PI)), true);
  tf.add(edge("odom", "base_link", 100, pose(1, 2, 0, 0.1)), false);
  tf.add(edge("odom", "base_link", 200, pose(3, 2, 0, 0.3)), false);
  tf.add(edge("base_link", "lidar", 0, base_lidar), true);
  tf.add(edge("base_link", "camera", 0, pose(0, 0, 1, 0)), true);

  expect_near(*tf.lookup("map", "lidar", 150),
              pose(10, 0, 0, M_PI) * pose(2, 2, 0, 0.2) * base_lidar);
  // Between two leaves: up to their common ancestor and down again.
  expect_near(*tf.lookup("camera", "lidar", 150), pose(0, 0, 1, 0).inverse() * base_lidar);
  expect_near(*tf.lookup("lidar", "lidar", 150), Eigen::Isometry3d::Identity());
  EXPECT_FALSE(tf.lookup("map", "lidar", 250)) << "the dynamic edge has no sample after 200";
  EXPECT_EQ(tf.root_of("lidar"), "map");
  EXPECT_EQ(tf.frames(), (std::vector<std::string>{"base_link", "camera", "lidar", "map", "odom"}));
}

TEST(TfBuffer, RefusesWhatIsNotATree) {
  TfBuffer tf;
  tf.add(edge("odom", "base_link", 0, pose(0, 0, 0, 0)), false);
  EXPECT_THROW(tf.add(edge("map", "base_link", 0, pose(0, 0, 0, 0)), false), Error)
      << "a second parent";
  EXPECT_THROW(tf.add(edge("base_link", "odom", 0, pose(0, 0, 0, 0)), false), Error) << "a cycle";
  EXPECT_THROW(tf.add(edge("odom", "base_link", 0, pose(0, 0, 0, 0)), true), Error)
      << "static and dynamic at once";
  EXPECT_THROW(tf.add(edge("a", "a", 0, pose(0, 0, 0, 0)), true), Error);
  tf.add(edge("world", "other", 0, pose(0, 0, 0, 0)), true);
  try {
    tf.lookup("odom", "other", 0);
    FAIL() << "frames of two trees";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("different tf trees"), std::string::npos)
        << error.what();
  }
  try {
    tf.lookup("odom", "velodyne", 0);
    FAIL() << "an unknown frame";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("'velodyne'"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace lidarpr::rosbag
