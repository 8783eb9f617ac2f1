// Threshold calibration and the replay's odometry drift, against cases worked out by hand.
#include "recognition/threshold_calibration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "support/error_matchers.h"

namespace lidarpr::recognition {
namespace {

using ::testing::HasSubstr;

/// Six queries: best candidates at 0.1 (right), 0.2 (right), 0.3 (wrong, a revisit exists),
/// 0.4 (right), none (a revisit exists) and 0.5 (wrong, no revisit).
std::vector<CalibrationSample> samples() {
  return {{true, 0.1f, true, true}, {true, 0.2f, true, true},   {true, 0.3f, false, true},
          {true, 0.4f, true, true}, {false, 0.0f, false, true}, {true, 0.5f, false, false}};
}

TEST(ThresholdCalibration, CountsFollowTheLoopClosureCounting) {
  // Threshold 0.35 accepts 0.1, 0.2 (true) and 0.3 (false); 0.4 and the query without a
  // candidate had a revisit: false negatives; 0.5 had none: a true negative.
  const ClosureCounts at_035 = count_closures(samples(), 0.35);
  EXPECT_EQ(at_035.true_positives, 2u);
  EXPECT_EQ(at_035.false_positives, 1u);
  EXPECT_EQ(at_035.false_negatives, 2u);
  EXPECT_EQ(at_035.true_negatives, 1u);
  EXPECT_DOUBLE_EQ(at_035.precision(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(at_035.recall(), 0.5);
  EXPECT_DOUBLE_EQ(at_035.f1(), 2 * (2.0 / 3.0) * 0.5 / (2.0 / 3.0 + 0.5));
  // Accepting nothing: precision 1 by convention, recall 0; the wrong candidate at 0.3
  // counts as a missed revisit.
  const ClosureCounts none = count_closures(samples(), 0.05);
  EXPECT_EQ(none.false_negatives, 5u);
  EXPECT_DOUBLE_EQ(none.precision(), 1.0);
  EXPECT_DOUBLE_EQ(none.recall(), 0.0);
  // A candidate exactly at the threshold is rejected (accept distance < threshold).
  EXPECT_EQ(count_closures(samples(), 0.2f).true_positives, 1u);
}

TEST(ThresholdCalibration, PicksTheLargestRecallAtTheTargetPrecisionOrMaxF1) {
  // Candidate thresholds: 0.05, 0.15, 0.25, 0.35, 0.45 and just above 0.5. Precision /
  // recall there: 1/0, 1/0.2, 1/0.4, 0.667/0.5, 0.75/0.75, 0.6/0.75.
  CalibrationConfig config;
  config.target = CalibrationTarget::kPrecision;
  config.target_precision = 0.99;
  Calibration c = calibrate_threshold(samples(), config);
  EXPECT_NEAR(c.threshold, 0.25, 1e-6);  // halfway between 0.2 and 0.3
  EXPECT_TRUE(c.target_met);
  EXPECT_EQ(c.counts.true_positives, 2u);
  EXPECT_DOUBLE_EQ(c.counts.recall(), 0.4);
  config.target_precision = 0.7;
  c = calibrate_threshold(samples(), config);
  EXPECT_NEAR(c.threshold, 0.45, 1e-6);
  EXPECT_DOUBLE_EQ(c.counts.precision(), 0.75);
  // Max-F1: 0.5 and 4/7 (twice), 0.75 at 0.45, 0.667 above 0.5.
  config.target = CalibrationTarget::kMaxF1;
  c = calibrate_threshold(samples(), config);
  EXPECT_NEAR(c.threshold, 0.45, 1e-6);
  EXPECT_DOUBLE_EQ(c.counts.f1(), 0.75);
  EXPECT_TRUE(c.target_met);
}

TEST(ThresholdCalibration, NoCandidateAtAllIsAnError) {
  const std::vector<CalibrationSample> empty = {{false, 0, false, true}, {false, 0, false, false}};
  EXPECT_THAT([&] { calibrate_threshold(empty, CalibrationConfig{}); },
              lidarpr::testing::ThrowsError(HasSubstr("no query of the validation session")));
}

}  // namespace
}  // namespace lidarpr::recognition
