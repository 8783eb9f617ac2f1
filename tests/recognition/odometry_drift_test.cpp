// The replays' simulated odometry: the random walk's statistics, and its systematic part
// (scale error, yaw bias) against a drive whose drift is worked out by hand.
#include "recognition/odometry_drift.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lidarpr::recognition {
namespace {

Eigen::Isometry3d at(double x, double y, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0);
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

double yaw_of(const Eigen::Isometry3d& T) {
  return std::atan2(T.linear()(1, 0), T.linear()(0, 0));
}

TEST(OdometryDrift, TheSystematicPartGrowsWithTheDistance) {
  OdometryDriftConfig config;
  config.translation_noise = 0;
  config.yaw_noise_deg_per_m = 0;
  config.scale_error = 0.01;
  config.yaw_bias_deg_per_m = 0.0;
  OdometryDrift scale(config, Rng(1));
  Eigen::Isometry3d estimate;
  for (int k = 0; k <= 100; ++k) estimate = scale.next(at(5.0 + k, 2.0, 0));  // 100 m east
  EXPECT_NEAR(estimate.translation().x(), 5.0 + 101.0, 1e-9);                 // 1 % too long
  EXPECT_NEAR(estimate.translation().y(), 2.0, 1e-9);

  // A yaw bias of 0.01 deg/m over 100 one-metre steps: the heading is 1 deg off, and step k
  // goes out at (k - 1) * 0.01 deg, so the end lies at sum_k (cos, sin) of those.
  config.scale_error = 0;
  config.yaw_bias_deg_per_m = 0.01;
  OdometryDrift yaw(config, Rng(1));
  for (int k = 0; k <= 100; ++k) estimate = yaw.next(at(k, 0, 0));
  EXPECT_NEAR(yaw_of(estimate) * 180.0 / M_PI, 1.0, 1e-9);
  double x = 0, y = 0;
  for (int k = 1; k <= 100; ++k) {
    const double heading = (k - 1) * 0.01 * M_PI / 180.0;
    x += std::cos(heading);
    y += std::sin(heading);
  }
  EXPECT_NEAR(estimate.translation().x(), x, 1e-9);
  EXPECT_NEAR(estimate.translation().y(), y, 1e-9);
  EXPECT_GT(estimate.translation().y(), 0.8);  // about 100 m * 0.5 deg
}

Eigen::Isometry3d straight(double x) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().x() = x;
  return pose;
}

TEST(OdometryDrift, WithoutNoiseTheEstimateIsTheTruth) {
  OdometryDrift drift({0.0, 0.0}, Rng(3));
  for (int i = 0; i < 20; ++i) {
    Eigen::Isometry3d truth = straight(1.5 * i);
    truth.rotate(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()));
    EXPECT_TRUE(drift.next(truth).isApprox(truth, 1e-12)) << i;
  }
}

TEST(OdometryDrift, ErrorsGrowAsARandomWalkOfTheDistance) {
  // 100 steps of 1 m along x. Per step the translation error has std 0.01 m per axis and
  // the yaw error std 0.2 deg: after 100 steps the heading error has std 0.2 * sqrt(100) =
  // 2 deg, and with yaw off the lateral error std 0.01 * sqrt(100) = 0.1 m.
  const int runs = 400;
  double heading2 = 0, lateral2 = 0;
  for (int run = 0; run < runs; ++run) {
    OdometryDrift turning({0.0, 0.2}, Rng(100 + static_cast<std::uint64_t>(run)));
    OdometryDrift sliding({0.01, 0.0}, Rng(900 + static_cast<std::uint64_t>(run)));
    Eigen::Isometry3d turned, slid;
    for (int i = 0; i <= 100; ++i) {
      turned = turning.next(straight(i));
      slid = sliding.next(straight(i));
    }
    const double heading_deg =
        std::atan2(turned.linear()(1, 0), turned.linear()(0, 0)) * 180.0 / M_PI;
    heading2 += heading_deg * heading_deg;
    lateral2 += slid.translation().y() * slid.translation().y();
  }
  EXPECT_NEAR(std::sqrt(heading2 / runs), 2.0, 0.2);
  EXPECT_NEAR(std::sqrt(lateral2 / runs), 0.1, 0.01);
  // One seed, one trajectory.
  OdometryDrift a({0.02, 0.1}, Rng(5)), b({0.02, 0.1}, Rng(5));
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(a.next(straight(i)).isApprox(b.next(straight(i)), 0.0));
  }
}

}  // namespace
}  // namespace lidarpr::recognition
