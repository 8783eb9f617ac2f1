// The information of the edges a replay feeds the graph, against the formulas of
// pose_graph_config.h worked out by hand.
#include "posegraph/information.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "support/error_matchers.h"

namespace lidarpr::posegraph {
namespace {

using lidarpr::testing::ThrowsError;

TEST(EdgeInformation, OdometryFollowsTheNoiseModelPerMetre) {
  OdometryNoiseModel model;
  model.translation_per_m = 0.02;
  model.rotation_deg_per_m = 0.05;
  model.min_translation_m = 0.01;
  model.min_rotation_deg = 0.1;
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.translation() = Eigen::Vector3d(3.0, 4.0, 0.0);            // 5 m
  step.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));  // the rotation plays no part
  const Matrix6d information = odometry_information(step, model);
  const double sigma_t = 0.02 * 5 + 0.01;                  // 0.11 m
  const double sigma_r = (0.05 * 5 + 0.1) * M_PI / 180.0;  // 0.35 deg
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(information(i, i), 1 / (sigma_t * sigma_t), 1e-9);
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(information(i, i), 1 / (sigma_r * sigma_r), 1e-6);
  EXPECT_EQ((information - Matrix6d(information.diagonal().asDiagonal())).norm(), 0.0);
  // Standing still: the floors.
  const Matrix6d still = odometry_information(Eigen::Isometry3d::Identity(), model);
  EXPECT_NEAR(still(0, 0), 1e4, 1e-6);
}

TEST(EdgeInformation, AClosureIsTrustedByItsFit) {
  ClosureNoiseModel model;
  model.min_translation_m = 0.05;
  model.lever_m = 10.0;
  // A loose fit: RMS 0.2 m, rotation 0.02 rad.
  const Matrix6d loose = closure_information(0.04, model);
  EXPECT_NEAR(loose(0, 0), 25.0, 1e-9);
  EXPECT_NEAR(loose(5, 5), 2500.0, 1e-6);
  // A perfect fit is held to the floor, not to an infinite weight.
  const Matrix6d perfect = closure_information(0.0, model);
  EXPECT_NEAR(perfect(0, 0), 400.0, 1e-9);
  EXPECT_NEAR(perfect(3, 3), 40000.0, 1e-6);
  EXPECT_THAT([&] { closure_information(-1.0, model); },
              ThrowsError(::testing::HasSubstr("fitness must be a finite")));
  EXPECT_THAT([&] { closure_information(std::nan(""), model); },
              ThrowsError(::testing::HasSubstr("got nan")));
}

}  // namespace
}  // namespace lidarpr::posegraph
