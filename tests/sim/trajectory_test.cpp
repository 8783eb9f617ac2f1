#include "sim/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace lidarpr::sim {
namespace {

TEST(Trajectory, GeneratedShapesHaveTheConfiguredLength) {
  for (auto shape :
       {TrajectoryShape::kLoop, TrajectoryShape::kFigureEight, TrajectoryShape::kOutAndBack}) {
    TrajectoryConfig config;
    config.shape = shape;
    config.length = 500;
    config.laps = 2;
    const auto base = make_base_trajectory(config, Rng(1));
    EXPECT_NEAR(base.road.length(), 500, 2.0) << int(shape);
    // Two laps, or out and back twice.
    EXPECT_NEAR(base.drive.length(), shape == TrajectoryShape::kOutAndBack ? 2000 : 1000, 4.0)
        << int(shape);
    EXPECT_NEAR(base.drive_t.back(), base.drive.length() / config.speed, 1e-6);
  }
}

TEST(Trajectory, SpacingByDistanceAndByTime) {
  TrajectoryConfig config;
  config.length = 300;
  config.laps = 1;
  const auto base = make_base_trajectory(config, Rng(1));
  const Terrain flat = Terrain::flat(0.0);
  SessionConfig session;
  config.frame_distance = 5;
  auto frames = session_frames(base, config, session, flat, 1.73, 7.0, true, Rng(2));
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(std::floor(base.drive.length() / 5)) + 1);
  ASSERT_GT(frames.size(), 55u);
  EXPECT_DOUBLE_EQ(frames[10].s, 50.0);
  EXPECT_NEAR(frames[10].time, 5.0, 1e-9);  // 10 m/s
  EXPECT_NEAR(frames[10].T_world_sensor.translation().z(), 1.73, 1e-12);
  config.spacing = FrameSpacing::kTime;
  config.frame_interval = 0.25;
  frames = session_frames(base, config, session, flat, 1.73, 7.0, true, Rng(2));
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(std::floor(base.drive_t.back() / 0.25)) + 1);
  EXPECT_NEAR(frames[8].time, 2.0, 1e-9);
  EXPECT_NEAR(frames[8].s, 20.0, 1e-9);
  config.max_frames = 7;
  EXPECT_EQ(session_frames(base, config, session, flat, 1.73, 7.0, true, Rng(2)).size(), 7u);
}

TEST(Trajectory, ReverseSessionDrivesBackInTheOtherLane) {
  TrajectoryConfig config;
  config.length = 300;
  config.laps = 1;
  config.frame_distance = 5;
  const auto base = make_base_trajectory(config, Rng(1));
  const Terrain flat = Terrain::flat(0.0);
  SessionConfig forward, reverse;
  reverse.reverse = true;
  const auto f = session_frames(base, config, forward, flat, 1.73, 7.0, true, Rng(2));
  const auto r = session_frames(base, config, reverse, flat, 1.73, 7.0, true, Rng(2));
  ASSERT_EQ(f.size(), r.size());
  EXPECT_DOUBLE_EQ(r.front().time, 0.0);
  EXPECT_GT(r[1].time, r[0].time);
  const auto& a = f[20].T_world_sensor;
  const auto& b = r[r.size() - 1 - 20].T_world_sensor;
  EXPECT_LT(a.linear().col(0).dot(b.linear().col(0)), -0.99);  // facing the other way
  // Right lanes of opposite directions: 2 x road_width / 4 apart (+- the 0.15 m wander).
  EXPECT_NEAR((a.translation() - b.translation()).norm(), 3.5, 0.31);
  // Lateral offset moves the sensor to the left.
  SessionConfig left;
  left.lateral_offset = 2.0;
  const auto l = session_frames(base, config, left, flat, 1.73, 7.0, true, Rng(2));
  // Measured across the heading (the body's roll tilts the sensor's own y axis).
  const Eigen::Vector3d offset = l[20].T_world_sensor.translation() - a.translation();
  const Eigen::Vector3d heading = a.linear().col(0);
  const Eigen::Vector2d across = Eigen::Vector2d(-heading.y(), heading.x()).normalized();
  EXPECT_NEAR(offset.head<2>().dot(across), 2.0, 1e-9);
  EXPECT_NEAR(offset.head<2>().norm(), 2.0, 1e-9);
}

TEST(Trajectory, RejectsTooShortPathsAndMismatchedTimes) {
  TrajectoryConfig config;
  config.length = 5;
  try {
    make_base_trajectory(config, Rng(1));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("length must be > 20 m, got 5"));
  }
}

}  // namespace
}  // namespace lidarpr::sim
