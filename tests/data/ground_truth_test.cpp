#include "data/ground_truth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ctime>

#include "core/error.h"
#include "core/rng.h"

namespace lidarpr::data {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<Eigen::Vector3d> random_positions(std::size_t n, double extent, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3d> out(n);
  for (auto& p : out)
    p = Eigen::Vector3d(rng.uniform(-extent, extent), rng.uniform(-extent, extent),
                        rng.uniform(-2.0, 2.0));
  return out;
}

double distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool planar) {
  return planar ? (a - b).head<2>().norm() : (a - b).norm();
}

/// Brute-force reference of find_positives.
std::vector<std::vector<std::size_t>> brute_force(const FrameSet& q, const FrameSet& d,
                                                  const RevisitCriteria& c, bool same) {
  std::vector<std::vector<std::size_t>> out(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    for (std::size_t j = 0; j < d.size(); ++j) {
      if (!(distance(q.positions[i], d.positions[j], c.planar) < c.distance_m)) continue;
      if (same && std::llabs(q.frame_ids[i] - d.frame_ids[j]) <= c.exclude_frames) continue;
      if (same && c.exclude_seconds > 0 && std::abs(q.times[i] - d.times[j]) <= c.exclude_seconds)
        continue;
      out[i].push_back(j);
    }
  }
  return out;
}

/// A trajectory that drives a loop twice (so it has revisits), 1 m per frame at 10 Hz.
FrameSet loop_trajectory(std::size_t n, double circumference) {
  FrameSet set;
  const double r = circumference / (2 * 3.14159265358979323846);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(i) / r;
    set.positions.emplace_back(r * std::cos(a), r * std::sin(a), 0.01 * static_cast<double>(i % 7));
    set.times.push_back(0.1 * static_cast<double>(i));
    set.frame_ids.push_back(static_cast<std::int64_t>(i));
  }
  return set;
}

TEST(PositionIndex, WithinAndNearestMatchBruteForce) {
  const auto points = random_positions(2000, 50.0, 7);
  const auto queries = random_positions(200, 55.0, 8);
  for (bool planar : {false, true}) {
    const PositionIndex index(points, planar);
    EXPECT_EQ(index.size(), 2000u);
    for (const auto& q : queries) {
      std::vector<std::size_t> expected;
      std::size_t best = 0;
      for (std::size_t j = 0; j < points.size(); ++j) {
        if (distance(q, points[j], planar) < 4.0) expected.push_back(j);
        if (distance(q, points[j], planar) < distance(q, points[best], planar)) best = j;
      }
      EXPECT_EQ(index.within(q, 4.0), expected);
      const auto nearest = index.nearest(q);
      ASSERT_TRUE(nearest);
      EXPECT_EQ(nearest->first, best);
      EXPECT_NEAR(nearest->second, distance(q, points[best], planar), 1e-9);
    }
  }
}

TEST(PositionIndex, EmptyAndDegenerate) {
  const PositionIndex empty({}, false);
  EXPECT_FALSE(empty.nearest(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(empty.within(Eigen::Vector3d::Zero(), 10).empty());
  // Identical positions; radius is strict (distance < radius).
  const PositionIndex same(
      {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(4, 1, 1)}, false);
  EXPECT_THAT(same.within(Eigen::Vector3d(1, 1, 1), 3.0), ElementsAre(0u, 1u));
  EXPECT_THAT(same.within(Eigen::Vector3d(1, 1, 1), 3.0 + 1e-9), ElementsAre(0u, 1u, 2u));
  // Planar ignores height.
  const PositionIndex flat({Eigen::Vector3d(0, 0, 100)}, true);
  EXPECT_THAT(flat.within(Eigen::Vector3d(0, 0, 0), 1.0), ElementsAre(0u));
}

TEST(FindPositives, MatchesBruteForceWithExclusions) {
  const FrameSet set = loop_trajectory(600, 200.0);
  for (const RevisitCriteria& c :
       {RevisitCriteria{5.0, false, 0, 0.0}, RevisitCriteria{5.0, true, 50, 0.0},
        RevisitCriteria{3.0, false, 0, 12.5}, RevisitCriteria{10.0, true, 10, 30.0}}) {
    EXPECT_EQ(find_positives(set, set, c, true), brute_force(set, set, c, true));
    EXPECT_EQ(find_positives(set, set, c, false), brute_force(set, set, c, false));
  }
}

TEST(FindPositives, SameSequenceSemantics) {
  const FrameSet set = loop_trajectory(450, 200.0);  // frame i and i+200 coincide
  RevisitCriteria c;
  c.distance_m = 0.5;
  auto positives = find_positives(set, set, c, true);
  EXPECT_THAT(positives[10], ElementsAre(210u, 410u));  // never itself
  positives = find_positives(set, set, c, false);
  EXPECT_THAT(positives[10], ElementsAre(10u, 210u, 410u));
  c.exclude_frames = 200;
  EXPECT_THAT(find_positives(set, set, c, true)[10], ElementsAre(410u));
  c.exclude_frames = 0;
  c.exclude_seconds = 20.5;  // 200 frames = 20 s: excluded too
  EXPECT_THAT(find_positives(set, set, c, true)[10], ElementsAre(410u));
  // Long argument form gives the same.
  EXPECT_EQ(find_positives(set.positions, set.times, set.frame_ids, set.positions, set.times,
                           set.frame_ids, c, true),
            find_positives(set, set, c, true));
  // Only frames 0..49 and 400..449 (each other's revisits) keep a positive.
  EXPECT_EQ(count_with_positives(find_positives(set, set, c, true)), 100u);
}

TEST(FindPositives, InconsistentSetsAreErrors) {
  FrameSet bad = loop_trajectory(10, 100.0);
  bad.times.pop_back();
  try {
    find_positives(bad, bad, RevisitCriteria{}, true);
    FAIL();
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("query frame set is inconsistent: 10 positions, 9 times, 10 frame ids"));
  }
  FrameSet nan = loop_trajectory(3, 100.0);
  nan.positions[1].x() = std::nan("");
  EXPECT_THROW(find_positives(nan, nan, RevisitCriteria{}, true), Error);
}

TEST(FindPositives, ThirtyThousandFramesWellUnderASecond) {
  // A 30k-frame sequence that loops 10 times around a 3 km circuit (many revisits).
  const FrameSet set = loop_trajectory(30000, 3000.0);
  RevisitCriteria c;
  c.exclude_seconds = 30.0;
  // CPU time of the process (all threads): stable when other jobs share the machine.
  const std::clock_t start = std::clock();
  const auto positives = find_positives(set, set, c, true);
  const double seconds = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  EXPECT_EQ(count_with_positives(positives), 30000u);  // every frame is seen on other laps
  EXPECT_GT(positives[0].size(), 9u * 8u);
  EXPECT_LT(seconds, 1.0);
}

}  // namespace
}  // namespace lidarpr::data
