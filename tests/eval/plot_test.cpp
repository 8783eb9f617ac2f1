#include "eval/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "eval/eval_fixtures.h"

namespace lidarpr::eval {
namespace {

cv::Mat decode(const std::string& png) {
  const std::vector<unsigned char> bytes(png.begin(), png.end());
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

std::size_t count_colour(const cv::Mat& image, cv::Vec3b bgr, int tolerance = 30) {
  std::size_t n = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - bgr[0]) + std::abs(p[1] - bgr[1]) + std::abs(p[2] - bgr[2]) <= tolerance)
        ++n;
    }
  }
  return n;
}

TEST(Plot, PrCurvesAreDrawnInDistinctColours) {
  PlotCurve a{"a", {0.0, 0.5, 1.0}, {1.0, 0.9, 0.5}};
  PlotCurve b{"b", {0.0, 1.0}, {1.0, 1.0}};
  const cv::Mat image = decode(render_pr_curves("test", {a, b}));
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 900);
  EXPECT_EQ(image.rows, 700 + 2 * 22 + 16);              // the axes, then a legend band of two rows
  EXPECT_GT(count_colour(image, {180, 119, 31}), 300u);  // first palette colour
  EXPECT_GT(count_colour(image, {14, 127, 255}), 300u);  // second
  EXPECT_EQ(count_colour(decode(render_pr_curves("test", {a})), {14, 127, 255}), 0u);
  // The legend is below the axes: its band holds both colours, the axes no legend box.
  const cv::Mat band = image(cv::Rect(0, 700, 900, image.rows - 700));
  EXPECT_GT(count_colour(band, {180, 119, 31}), 20u);
  EXPECT_GT(count_colour(band, {14, 127, 255}), 20u);
  EXPECT_THROW(render_pr_curves("none", {}), Error);
}

TEST(Plot, ThirteenCurvesHaveThirteenColours) {
  std::vector<PlotCurve> curves;
  for (int c = 0; c < 13; ++c) {
    curves.push_back(
        {"curve " + std::to_string(c), {0.0, 1.0}, {0.05 + 0.07 * c, 0.05 + 0.07 * c}});
  }
  const cv::Mat image = decode(render_pr_curves("thirteen", curves));
  ASSERT_EQ(image.rows, 700 + 13 * 22 + 16);
  // Each legend entry's line, sampled at its start (inside the first dash of every style):
  // thirteen different colours, where tab10 alone repeated its first three.
  std::set<std::array<int, 3>> colours;
  for (int c = 0; c < 13; ++c) {
    const cv::Vec3b p = image.at<cv::Vec3b>(700 + 18 + 22 * c - 5, 90 + 1);
    EXPECT_LT(p[0] + p[1] + p[2], 3 * 250) << "legend entry " << c << " has no line";
    colours.insert({p[0], p[1], p[2]});
  }
  EXPECT_EQ(colours.size(), 13u);
}

TEST(Plot, TrajectoryColoursQueriesByOutcome) {
  const bank::DescriptorBank bank = testing::make_bank({});
  EvaluationResult result;
  for (std::size_t i = 0; i < 30; ++i) {
    QueryOutcome o;
    o.has_positive = i % 3 != 2;
    o.correct = i % 3 == 0;
    result.outcomes.push_back(o);
    result.query_rows.push_back(i * 10);
  }
  const cv::Mat image = decode(render_trajectory("map", result, bank, bank));
  ASSERT_FALSE(image.empty());
  EXPECT_GT(count_colour(image, {60, 170, 40}), 20u);   // correct
  EXPECT_GT(count_colour(image, {40, 40, 220}), 20u);   // wrong
  EXPECT_GT(count_colour(image, {200, 120, 30}), 20u);  // no revisit
}

TEST(Plot, TrajectoriesOverlayTheirPathsAndTheClosures) {
  // The truth a 40 m square; the odometry the same square drifted 8 m north-east, the
  // optimised one 1 m off: each path drawn in its colour, the closures on the truth.
  std::vector<Eigen::Vector3d> truth, odometry, optimized;
  for (int k = 0; k < 160; ++k) {
    const double s = k % 40;
    const int side = (k / 40) % 4;
    const Eigen::Vector3d p = side == 0   ? Eigen::Vector3d(s, 0, 0)
                              : side == 1 ? Eigen::Vector3d(40, s, 0)
                              : side == 2 ? Eigen::Vector3d(40 - s, 40, 0)
                                          : Eigen::Vector3d(0, 40 - s, 0);
    truth.push_back(p);
    odometry.push_back(p + Eigen::Vector3d(8, 8, 0) * (k / 160.0));
    optimized.push_back(p + Eigen::Vector3d(1, 0, 0));
  }
  const std::vector<LoopEdge> edges{{150, 10, true}, {120, 60, false}};
  const cv::Mat image = decode(render_trajectories(
      "paths", {{"ground truth", truth}, {"odometry", odometry}, {"optimised", optimized}}, edges));
  ASSERT_FALSE(image.empty());
  EXPECT_GT(count_colour(image, {0, 140, 255}, 20), 100u);   // odometry, orange
  EXPECT_GT(count_colour(image, {200, 110, 20}, 20), 100u);  // optimised, blue
  EXPECT_GT(count_colour(image, {60, 170, 40}, 20), 20u);    // the true closure
  EXPECT_GT(count_colour(image, {40, 40, 220}, 20), 20u);    // the false one
  EXPECT_THROW(render_trajectories("none", {}, {}), Error);
  EXPECT_THROW(render_trajectories("five", std::vector<LabelledPath>(5, {"x", truth}), {}), Error);
  EXPECT_THROW(render_trajectories("edge", {{"truth", truth}}, {{500, 1, true}}), Error);
}

}  // namespace
}  // namespace lidarpr::eval
