// The replay engine of `lidarpr loop` (experiment/loop_replay_engine.h) on a tiny session held
// in memory: two laps over the same places, each scan's centroid its place (the centroid
// describer), so every revisit's candidate and the truth's verdict are known by construction.
// Also the false-closure draws and the run's summary counts and percentiles.
#include "experiment/loop_replay_engine.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "experiment/false_closures.h"
#include "experiment/loop_run_files.h"
#include "recognition/centroid_describer.h"

namespace lidarpr::experiment {
namespace {

using recognition::EntryTruth;
using recognition::PlaceRecognizer;

constexpr std::size_t kPlacesPerLap = 20;
constexpr double kLapRadiusM = 40.0;  // neighbours 12.6 m apart: no two places within 5 m

/// Frames every second along `laps` laps of a circle, the second lap `second_lap_dz` above the
/// first; a frame's scan is four points around its world position (the centroid describer's
/// descriptor is the place).
class TwoLapSession final : public data::Sequence {
 public:
  explicit TwoLapSession(int laps = 2, double second_lap_dz = 0.0)
      : Sequence("memory/laps", data::sensor_model_preset("hdl64e"), true) {
    std::vector<data::FrameInfo> frames;
    for (std::size_t i = 0; i < kPlacesPerLap * static_cast<std::size_t>(laps); ++i) {
      data::FrameInfo frame;
      frame.frame_id = static_cast<std::int64_t>(i);
      frame.timestamp_s = static_cast<double>(i);
      const double angle = 2 * M_PI * static_cast<double>(i % kPlacesPerLap) / kPlacesPerLap;
      frame.T_world_sensor.translation() =
          Eigen::Vector3d(kLapRadiusM * std::cos(angle), kLapRadiusM * std::sin(angle),
                          i >= kPlacesPerLap ? second_lap_dz : 0.0);
      frames.push_back(frame);
    }
    set_frames(std::move(frames), data::FrameSelectionConfig{});
  }
  std::string provenance() const override { return "in memory"; }

 protected:
  data::Scan read_scan(const data::FrameInfo& frame, data::ScanReadStats*) const override {
    const Eigen::Vector3d p = frame.T_world_sensor.translation();
    data::Scan scan;
    for (const auto& [dx, dy] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
      scan.points.push_back({static_cast<float>(p.x() + dx), static_cast<float>(p.y() + dy),
                             static_cast<float>(p.z()), 0.5f});
    }
    return scan;
  }
};

std::unique_ptr<PlaceRecognizer> centroid_recognizer(double exclude_recent_s = 5.0) {
  recognition::LoopPolicy policy;
  policy.exclude_recent_s = exclude_recent_s;
  policy.threshold = 0.01;  // an exact revisit only: neighbours are ~0.09 apart
  policy.verification.method = recognition::VerificationMethod::kNone;
  return std::make_unique<PlaceRecognizer>(std::make_unique<testing::CentroidDescriber>(), policy);
}

ReplaySettings exact_odometry() {
  ReplaySettings settings;
  settings.odometry.translation_noise = 0;
  settings.odometry.yaw_noise_deg_per_m = 0;
  return settings;
}

TEST(LoopReplayEngine, TheSecondLapClosesOnTheFirstLapsPlacesAndTheTruthJudgesEachScan) {
  const TwoLapSession session;
  const auto recognizer = centroid_recognizer();
  EntryTruth truth;
  const auto rows = replay(exact_odometry(), session, *recognizer, truth, 0.0);
  ASSERT_EQ(rows.size(), 2 * kPlacesPerLap);
  EXPECT_EQ(truth.positions.size(), 2 * kPlacesPerLap);  // the truth grew with the replay
  EXPECT_EQ(recognizer->size(), 2 * kPlacesPerLap);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    SCOPED_TRACE("scan " + std::to_string(i));
    const ReplayRow& row = rows[i];
    EXPECT_EQ(row.frame_id, static_cast<std::int64_t>(i));
    EXPECT_DOUBLE_EQ(row.timestamp_s, static_cast<double>(i));
    EXPECT_EQ(row.decision.id, static_cast<std::int64_t>(i));
    EXPECT_FALSE(row.decision.pending);
    // Without drift the odometry is the truth.
    EXPECT_LT((row.estimate.translation() - row.truth.translation()).norm(), 1e-9);
    const bool second_lap = i >= kPlacesPerLap;
    EXPECT_EQ(row.revisit_exists, second_lap);
    EXPECT_EQ(row.decision.accepted, second_lap);
    EXPECT_EQ(row.correct, second_lap);
    if (second_lap) {
      ASSERT_TRUE(row.decision.candidate);
      EXPECT_EQ(row.decision.candidate->id, static_cast<std::int64_t>(i - kPlacesPerLap));
      EXPECT_NEAR(row.truth_distance_m, 0.0, 1e-9);
    }
  }
  const auto summary = summarize_replay(rows, 0.01, 1.0);
  EXPECT_EQ(summary.counts.true_positives, kPlacesPerLap);
  EXPECT_EQ(summary.counts.true_negatives, kPlacesPerLap);
  EXPECT_EQ(summary.counts.false_positives + summary.counts.false_negatives, 0u);
  EXPECT_DOUBLE_EQ(summary.scans_per_second, 2.0 * kPlacesPerLap);
}

TEST(LoopReplayEngine, NoRevisitExistsWhereTheTemporalExclusionCoversTheWholeSession) {
  const TwoLapSession session;
  const auto recognizer = centroid_recognizer(/*exclude_recent_s=*/100.0);
  EntryTruth truth;
  const auto rows = replay(exact_odometry(), session, *recognizer, truth, 0.0);
  for (const auto& row : rows) {
    EXPECT_FALSE(row.revisit_exists) << "scan " << row.frame_id;
    EXPECT_FALSE(row.decision.accepted) << "scan " << row.frame_id;
  }
}

TEST(LoopReplayEngine, ATimeOffsetShiftsEveryStampTheRecognizerSees) {
  const TwoLapSession session(1);
  const auto recognizer = centroid_recognizer();
  EntryTruth truth;
  const auto rows = replay(exact_odometry(), session, *recognizer, truth, 1000.0);
  ASSERT_EQ(rows.size(), kPlacesPerLap);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_DOUBLE_EQ(rows[i].timestamp_s, 1000.0 + static_cast<double>(i));
    EXPECT_DOUBLE_EQ(recognizer->entry(static_cast<std::int64_t>(i)).timestamp_s,
                     1000.0 + static_cast<double>(i));
  }
}

TEST(LoopReplayEngine, APlanarReplayJudgesRevisitsInXAndYOnly) {
  // The second lap 10 m above the first: a revisit in the plane, not in 3-D.
  const TwoLapSession session(2, /*second_lap_dz=*/10.0);
  for (const bool planar : {false, true}) {
    SCOPED_TRACE(planar ? "planar" : "3-D");
    const auto recognizer = centroid_recognizer();
    ReplaySettings settings = exact_odometry();
    settings.planar = planar;
    EntryTruth truth;
    const auto rows = replay(settings, session, *recognizer, truth, 0.0);
    for (std::size_t i = kPlacesPerLap; i < rows.size(); ++i) {
      EXPECT_EQ(rows[i].revisit_exists, planar) << "scan " << i;
    }
  }
}

TEST(LoopReplayEngine, TheSeedDecidesTheOdometrysDrift) {
  const TwoLapSession session;
  const auto estimates = [&](std::uint64_t seed) {
    ReplaySettings settings;  // the default drift: 1 % of each step, 0.01 deg/m
    settings.seed = seed;
    const auto recognizer = centroid_recognizer();
    EntryTruth truth;
    std::vector<Eigen::Vector3d> out;
    for (const auto& row : replay(settings, session, *recognizer, truth, 0.0)) {
      out.push_back(row.estimate.translation());
    }
    return out;
  };
  const auto first = estimates(7), again = estimates(7), other = estimates(8);
  ASSERT_EQ(first.size(), other.size());
  EXPECT_EQ(first, again);
  EXPECT_NE(first, other);
  EXPECT_LT((first.front() - Eigen::Vector3d(kLapRadiusM, 0, 0)).norm(), 1e-9);  // starts true
  EXPECT_GT((first.back() - session.frames().back().T_world_sensor.translation()).norm(), 1e-3);
}

TEST(FalseClosures, InjectionsAreDrawnFromTheSecondHalfInOrder) {
  const auto scans = injection_scans(40, 6, Rng(3));
  ASSERT_EQ(scans.size(), 6u);
  EXPECT_TRUE(std::is_sorted(scans.begin(), scans.end()));
  for (const auto scan : scans) {
    EXPECT_GE(scan, 20u);
    EXPECT_LT(scan, 40u);
  }
  EXPECT_EQ(injection_scans(40, 6, Rng(3)), scans);
  EXPECT_TRUE(injection_scans(40, 0, Rng(3)).empty());
  EXPECT_TRUE(injection_scans(3, 6, Rng(3)).empty());
}

TEST(LoopReplayJudgement, AMeasuredRelativePoseIsWrongBeyondOneMetreOrTwoDegrees) {
  Eigen::Isometry3d candidate = Eigen::Isometry3d::Identity(), query = candidate;
  candidate.translation() = Eigen::Vector3d(10, 0, 0);
  query.translation() = Eigen::Vector3d(12, 1, 0);
  const Eigen::Isometry3d truth = candidate.inverse() * query;
  EXPECT_FALSE(wrong_relative_pose(candidate, query, truth));
  Eigen::Isometry3d off = truth;
  off.translation().x() += 0.9;
  EXPECT_FALSE(wrong_relative_pose(candidate, query, off));
  off.translation().x() += 0.2;  // 1.1 m off
  EXPECT_TRUE(wrong_relative_pose(candidate, query, off));
  const Eigen::Isometry3d turned =
      truth * Eigen::AngleAxisd(2.5 * M_PI / 180, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(wrong_relative_pose(candidate, query, turned));
}

TEST(LoopReplaySummary, PercentilesAreNearestRankAndCountsFollowTheVerdicts) {
  std::vector<double> values;
  for (int v = 100; v >= 1; --v) values.push_back(v);
  const LatencySummary s = summarize(values);
  EXPECT_DOUBLE_EQ(s.p50, 50);
  EXPECT_DOUBLE_EQ(s.p95, 95);
  EXPECT_DOUBLE_EQ(s.p99, 99);
  EXPECT_DOUBLE_EQ(s.max, 100);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_DOUBLE_EQ(summarize({}).p50, 0);

  // accepted & correct, accepted & wrong, rejected with a revisit, rejected without, and a
  // rejection for a full queue.
  std::vector<ReplayRow> rows(5);
  rows[0].decision.accepted = rows[0].correct = true;
  rows[1].decision.accepted = true;
  rows[2].revisit_exists = true;
  rows[4].decision.reason = "verification queue full (8 waiting)";
  const auto summary = summarize_replay(rows, 0.2, 0.0);
  EXPECT_EQ(summary.counts.true_positives, 1u);
  EXPECT_EQ(summary.counts.false_positives, 1u);
  EXPECT_EQ(summary.counts.false_negatives, 1u);
  EXPECT_EQ(summary.counts.true_negatives, 2u);
  EXPECT_EQ(summary.rejected_queue_full, 1u);
  EXPECT_DOUBLE_EQ(summary.scans_per_second, 0.0);
  EXPECT_DOUBLE_EQ(summary.threshold, 0.2);
}

}  // namespace
}  // namespace lidarpr::experiment
