// The replay's pose graph (experiment/loop_graph.h): a scan after a closure is placed by the
// odometry's step from the corrected pose, not where the drift put it.
#include "experiment/loop_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "core/error.h"

namespace lidarpr::experiment {
namespace {

Eigen::Isometry3d at_x(double x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = x;
  return T;
}

TEST(LoopGraph, ScansAfterAClosureStartFromTheCorrectedPose) {
  LoopGraph graph({});
  // Odometry 2 % long on a straight 10 m drive (within the default noise model): estimates at
  // 0, 1.02, ..., 10.2 m.
  for (int k = 0; k <= 10; ++k) graph.add_scan(at_x(1.02 * k));
  EXPECT_NEAR(graph.predict(at_x(11.22)).translation().x(), 11.22, 1e-9);  // no closure yet
  // A closure: scan 10 is 10 m from scan 0 (the truth), measured tightly.
  const auto optimization = graph.add_closure(0, 10, at_x(10.0), 0.0);
  EXPECT_GT(optimization.iterations, 0);
  const double corrected = graph.poses().back().translation().x();
  EXPECT_LT(std::abs(corrected - 10.0), 0.05);  // the closure pulled it back from 10.2
  // The next scan: the odometry's step (1.02 m) from the corrected pose.
  EXPECT_NEAR(graph.predict(at_x(11.22)).translation().x(), corrected + 1.02, 1e-9);
  graph.add_scan(at_x(11.22));
  EXPECT_EQ(graph.size(), 12u);
  EXPECT_NEAR(graph.poses().back().translation().x(), corrected + 1.02, 1e-9);
  ASSERT_EQ(graph.closures().size(), 1u);
  EXPECT_FALSE(graph.closures()[0].injected);
  EXPECT_LT(graph.closure_errors()[0], graph.loss_scale());
}

}  // namespace
}  // namespace lidarpr::experiment

namespace lidarpr::experiment {
namespace {

TEST(LoopGraph, APriorMapAnchorsTheSessionThatClosesOntoIt) {
  LoopGraph graph({});
  // A prior map of 11 entries along x (0 .. 100 m), one without a pose; then a session whose
  // odometry is in its own frame (starting at 0) although it truly starts at x = 50 m.
  std::vector<std::optional<Eigen::Isometry3d>> prior;
  for (int k = 0; k <= 10; ++k) prior.emplace_back(at_x(10.0 * k));
  prior[3].reset();
  graph.add_prior(prior);
  EXPECT_EQ(graph.prior_size(), 11u);
  EXPECT_FALSE(graph.can_close_with(3));
  EXPECT_TRUE(graph.can_close_with(4));
  for (int k = 0; k <= 5; ++k) graph.add_scan(at_x(1.02 * 10.0 * k));  // nodes 11 .. 16
  EXPECT_THROW(graph.add_closure(3, 11, Eigen::Isometry3d::Identity(), 0.0), Error);
  // Located: the session's frame is 50 m along the map's; its nodes move there.
  graph.rebase(at_x(50.0));
  EXPECT_NEAR(graph.scan_poses().front().translation().x(), 50.0, 1e-9);
  EXPECT_NEAR(graph.scan_poses().back().translation().x(), 50.0 + 51.0, 1e-9);
  // Closures of the first and last session scans onto the map's entries at 50 and 100 m: the
  // map's nodes stay where they are, the session's drift (2 % long) is taken out.
  graph.add_closure(5, 11, Eigen::Isometry3d::Identity(), 0.0);
  graph.add_closure(10, 16, Eigen::Isometry3d::Identity(), 0.0);
  const auto poses = graph.poses();
  for (int k = 0; k <= 10; ++k) {
    if (k == 3) continue;
    EXPECT_NEAR(poses[static_cast<std::size_t>(k)].translation().x(), 10.0 * k, 1e-9);
  }
  EXPECT_NEAR(graph.scan_poses().front().translation().x(), 50.0, 0.05);
  EXPECT_NEAR(graph.scan_poses().back().translation().x(), 100.0, 0.05);
  EXPECT_NEAR(graph.predict(at_x(61.2)).translation().x(),
              graph.scan_poses().back().translation().x() + 10.2, 1e-6);
  EXPECT_THROW(graph.add_prior(prior), Error);  // only before the first scan
}

}  // namespace
}  // namespace lidarpr::experiment
