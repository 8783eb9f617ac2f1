#include "projection/scan_statistics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "data/sensor_model.h"

namespace lidarpr::projection {
namespace {

using ::testing::ElementsAre;
using ::testing::FloatEq;
using ::testing::UnorderedElementsAre;

data::Point at_azimuth(double azimuth, double range, float intensity) {
  return {static_cast<float>(range * std::cos(azimuth)),
          static_cast<float>(range * std::sin(azimuth)), 0.0f, intensity};
}

const std::vector<float>& of(const ScanMeasurement& m, Statistic s) {
  return m[static_cast<std::size_t>(s)];
}

// Seven points, five inside the paper's ROI (x, y in (-40, 40), z in (-1.5, 1.5)); two of
// them are range-image neighbours (same elevation, azimuths one column apart) at ranges
// `near` and `far`.
data::Scan seven_points(double near, double far) {
  constexpr double kColumn = 2 * M_PI / 512;
  data::Scan scan;
  scan.points = {{10, 0, 0.5f, 0.2f},         {-10, 5, -1.0f, 0.4f},
                 {0, -10, 1.0f, 0.6f},        {50, 0, 0, 0.9f},  // outside in x
                 {5, 5, -2.0f, 0.1f},                            // outside in z
                 at_azimuth(1.0, near, 0.3f), at_azimuth(1.0 + kColumn, far, 0.5f)};
  return scan;
}

ScanStatistician statistician() {
  return ScanStatistician(PreprocessConfig{}, data::sensor_model_preset("hdl64e"),
                          StatisticsOptions{});
}

TEST(ScanStatistics, CountsSharesAndPooledValuesOfOneScan) {
  const auto m = statistician().measure(seven_points(20, 25));
  EXPECT_THAT(of(m, Statistic::kPoints), ElementsAre(7.0f));
  EXPECT_THAT(of(m, Statistic::kRoiPoints), ElementsAre(5.0f));
  EXPECT_THAT(of(m, Statistic::kRoiShare), ElementsAre(FloatEq(5.0f / 7)));
  EXPECT_THAT(of(m, Statistic::kRoiAboveZero),
              ElementsAre(FloatEq(2.0f / 5)));  // z = 0 is not above
  EXPECT_THAT(of(m, Statistic::kRoiZ), UnorderedElementsAre(0.5f, -1.0f, 1.0f, 0.0f, 0.0f));
  EXPECT_THAT(of(m, Statistic::kRoiIntensity), UnorderedElementsAre(0.2f, 0.4f, 0.6f, 0.3f, 0.5f));
  // Five points far apart: five pixels of 128 x 128 in both top-down views.
  EXPECT_THAT(of(m, Statistic::kBevOccupancy), ElementsAre(FloatEq(5.0f / (128 * 128))));
  EXPECT_THAT(of(m, Statistic::kPolarOccupancy), ElementsAre(FloatEq(5.0f / (128 * 128))));
  EXPECT_THAT(of(m, Statistic::kBevZ), UnorderedElementsAre(0.5f, -1.0f, 1.0f, 0.0f, 0.0f));
  EXPECT_THAT(of(m, Statistic::kBevIntensity), UnorderedElementsAre(0.2f, 0.4f, 0.6f, 0.3f, 0.5f));
  EXPECT_EQ(of(m, Statistic::kBevCurvature).size(), 5u);
  // 20 m beside 25 m differ by more than 10 % of 20 m: both pixels are at an edge, 2 of 5.
  EXPECT_THAT(of(m, Statistic::kRangeDepthEdges), ElementsAre(FloatEq(0.4f)));
}

TEST(ScanStatistics, NeighboursWithinTheRatioAreNoDepthEdge) {
  const auto smooth = statistician().measure(seven_points(20, 21.9));
  EXPECT_THAT(of(smooth, Statistic::kRangeDepthEdges), ElementsAre(0.0f));
  StatisticsOptions strict;
  strict.depth_edge_ratio = 0.05;
  const auto m = ScanStatistician(PreprocessConfig{}, data::sensor_model_preset("hdl64e"), strict)
                     .measure(seven_points(20, 21.9));
  EXPECT_THAT(of(m, Statistic::kRangeDepthEdges), ElementsAre(FloatEq(0.4f)));
}

TEST(ScanStatistics, PoolingKeepsPerScanValuesAndSubsamplesTheRest) {
  const auto m = statistician().measure(seven_points(20, 25));
  DatasetStatistics pooled;
  pooled.add(m, 2);
  pooled.add(m, 2);
  EXPECT_EQ(pooled.scans, 2u);
  EXPECT_THAT(pooled.of(Statistic::kRoiPoints), ElementsAre(5.0f, 5.0f));
  EXPECT_EQ(pooled.of(Statistic::kRoiZ).size(), 4u);  // 2 of 5 from each scan
  DatasetStatistics all;
  all.merge(pooled);
  all.merge(pooled);
  EXPECT_EQ(all.scans, 4u);
  EXPECT_EQ(all.of(Statistic::kBevZ).size(), 8u);
}

TEST(ScanStatistics, EvenlySpacedFramesIncludeBothEnds) {
  EXPECT_THAT(evenly_spaced_frames(10, 4), ElementsAre(0u, 3u, 6u, 9u));
  EXPECT_THAT(evenly_spaced_frames(3, 0), ElementsAre(0u, 1u, 2u));
  EXPECT_THAT(evenly_spaced_frames(3, 5), ElementsAre(0u, 1u, 2u));
  EXPECT_THAT(evenly_spaced_frames(9, 1), ElementsAre(0u));
}

TEST(ScanStatistics, RejectsBadOptions) {
  StatisticsOptions options;
  options.image_size = 1;
  EXPECT_THROW(ScanStatistician(PreprocessConfig{}, data::sensor_model_preset("hdl64e"), options),
               Error);
  options = {};
  options.depth_edge_ratio = 0;
  EXPECT_THROW(ScanStatistician(PreprocessConfig{}, data::sensor_model_preset("hdl64e"), options),
               Error);
}

}  // namespace
}  // namespace lidarpr::projection
