// The replay's pose graph (experiment/loop_graph.h): a scan after a closure is placed by the
// odometry's step from the corrected pose, not where the drift put it.
#include "experiment/loop_graph.h"

#include <gtest/gtest.h>

#include <cmath>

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
