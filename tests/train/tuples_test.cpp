#include "train/tuples.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "core/error.h"
#include "synthetic.h"
#include "train/epoch_plan.h"
#include "train/mining.h"
#include "train/validation.h"

namespace lidarpr::train {
namespace {

using ::testing::HasSubstr;

TupleConfig paper_tuples() {
  return TupleConfig{};
}

TEST(TupleSampler, PositivesAndNegativesFollowThePoseThresholds) {
  const auto pool = testing::loop_frames(2, 120, 40.0);  // ~2.1 m between frames
  TupleConfig config = paper_tuples();
  config.exclude_frames = 20;
  const TupleSampler sampler(pool, config);
  // Only the second lap has revisits once the own pass is excluded... and the first lap
  // sees the second lap's frames: every frame is an anchor.
  EXPECT_EQ(sampler.anchors().size(), pool.size());
  EXPECT_EQ(sampler.skipped_without_positive(), 0u);
  for (std::size_t a : {std::size_t{0}, std::size_t{57}, std::size_t{200}}) {
    for (std::size_t p : sampler.positives(a)) {
      EXPECT_NE(p, a);
      EXPECT_LT(sampler.distance(a, p), 5.0);
      EXPECT_GT(std::llabs(pool.frame_ids[p] - pool.frame_ids[a]), 20);
    }
    // Brute-force reference of the negative set.
    std::size_t negatives = 0;
    for (std::size_t j = 0; j < pool.size(); ++j) {
      const bool far = (pool.positions[j] - pool.positions[a]).norm() >= 10.0;
      EXPECT_EQ(sampler.is_negative(a, j), far) << a << " " << j;
      negatives += far ? 1 : 0;
    }
    EXPECT_EQ(sampler.negative_count(a), negatives);
  }
  Rng rng(1);
  for (std::size_t a : sampler.anchors()) {
    const Tuple t = sampler.random_tuple(a, rng);
    ASSERT_EQ(t.negatives.size(), 10u);
    EXPECT_LT(sampler.distance(a, t.positive), 5.0);
    const std::set<std::size_t> unique(t.negatives.begin(), t.negatives.end());
    EXPECT_EQ(unique.size(), 10u);
    for (std::size_t n : t.negatives) EXPECT_GT(sampler.distance(a, n), 10.0);
  }
}

// Three passes of one loop, the middle one driven the other way: frame ids run on, the
// sensor's forward axis is the direction of travel.
data::FrameSet passes_both_ways(int per_lap, double radius) {
  data::FrameSet set;
  for (int lap = 0; lap < 3; ++lap) {
    const double direction = lap == 1 ? -1.0 : 1.0;
    for (int i = 0; i < per_lap; ++i) {
      const double angle = direction * 2.0 * M_PI * i / per_lap;
      set.positions.emplace_back(radius * std::cos(angle), radius * std::sin(angle), 0.0);
      set.headings.emplace_back(-direction * std::sin(angle), direction * std::cos(angle), 0.0);
      set.frame_ids.push_back(static_cast<std::int64_t>(set.frame_ids.size()));
      set.times.push_back(0.1 * static_cast<double>(set.times.size()));
    }
  }
  return set;
}

TEST(TupleSampler, HeadingAwarePositivesFaceTheAnchorsWay) {
  const int per_lap = 120;
  const auto pool = passes_both_ways(per_lap, 40.0);
  TupleConfig config = paper_tuples();
  config.exclude_frames = 20;
  const TupleSampler any_heading(pool, config);
  config.max_heading_difference_deg = 45.0;
  const TupleSampler heading_aware(pool, config);
  const auto lap_of = [&](std::size_t frame) { return static_cast<int>(frame) / per_lap; };
  std::size_t reversed_before = 0;
  for (const std::size_t anchor : {std::size_t{3}, std::size_t{70}, std::size_t{250}}) {
    for (const std::size_t p : any_heading.positives(anchor)) reversed_before += lap_of(p) == 1;
    ASSERT_FALSE(heading_aware.positives(anchor).empty()) << anchor;
    for (const std::size_t p : heading_aware.positives(anchor)) {
      EXPECT_NE(lap_of(p), 1) << "anchor " << anchor << " got the reverse pass's frame " << p;
      EXPECT_GT(pool.headings[p].dot(pool.headings[anchor]), std::cos(M_PI / 4));
      EXPECT_LT(heading_aware.distance(anchor, p), 5.0);
    }
    // Turned away but close: not a positive, nor a negative.
    for (std::size_t j = per_lap; j < 2u * per_lap; ++j) {
      if (heading_aware.distance(anchor, j) < 5.0) {
        EXPECT_FALSE(heading_aware.is_negative(anchor, j));
      }
    }
  }
  EXPECT_GT(reversed_before, 0u);  // without the heading, the reverse pass counts
  // The middle pass faces neither other pass: what positives its frames keep are its own
  // (where the loop closes, frame ids far apart); mid-lap it has none.
  for (std::size_t anchor = per_lap; anchor < 2u * per_lap; ++anchor) {
    for (const std::size_t p : heading_aware.positives(anchor)) EXPECT_EQ(lap_of(p), 1);
  }
  EXPECT_TRUE(heading_aware.positives(per_lap + 60).empty());
  EXPECT_FALSE(any_heading.positives(per_lap + 60).empty());
}

TEST(TupleSampler, AWindowedViewsPositivesFaceWithinHalfItsWindow) {
  TupleConfig tuples = paper_tuples();
  EXPECT_EQ(facing_within_window(tuples, 90.0).max_heading_difference_deg, 45.0);
  tuples.max_heading_difference_deg = 30.0;  // narrower: kept
  EXPECT_EQ(facing_within_window(tuples, 90.0).max_heading_difference_deg, 30.0);
  tuples.max_heading_difference_deg = 120.0;  // wider than half the window: narrowed
  EXPECT_EQ(facing_within_window(tuples, 90.0).max_heading_difference_deg, 45.0);
  EXPECT_EQ(facing_within_window(tuples, 90.0).positive_distance_m, tuples.positive_distance_m);
}

TEST(TupleSampler, HeadingAwarePositivesNeedHeadings) {
  auto pool = testing::loop_frames(2, 100, 40.0);  // positions only
  TupleConfig config = paper_tuples();
  config.max_heading_difference_deg = 30.0;
  try {
    TupleSampler sampler(pool, config);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("train.tuples.max_heading_difference_deg = 30 needs the "
                                    "sensors' headings, but this pool has 0 for 200 frames"));
  }
}

TEST(TupleSampler, AnchorsWithoutPositiveAreSkippedAndCounted) {
  auto pool = testing::loop_frames(1, 100, 40.0);
  // Append a second pass over only the first 20 frames' places.
  const std::size_t first_lap = pool.size();
  for (std::size_t i = 0; i < 20; ++i) {
    pool.positions.push_back(pool.positions[i] + Eigen::Vector3d(0.5, 0, 0));
    pool.frame_ids.push_back(static_cast<std::int64_t>(first_lap + i));
    pool.times.push_back(0.1 * static_cast<double>(first_lap + i));
  }
  TupleConfig config;
  config.exclude_frames = 10;
  const TupleSampler sampler(pool, config);
  // Revisited: frames 0..19 (and ~a neighbour on each end within 5 m) and the 20 repeats.
  EXPECT_GE(sampler.anchors().size(), 40u);
  EXPECT_LE(sampler.anchors().size(), 46u);
  EXPECT_EQ(sampler.anchors().size() + sampler.skipped_without_positive() +
                sampler.skipped_without_negatives(),
            pool.size());
  EXPECT_GT(sampler.skipped_without_positive(), 70u);
}

TEST(TupleSampler, NoPositivesAtAllIsAClearError) {
  data::FrameSet pool;  // a straight drive: no revisit
  for (int i = 0; i < 100; ++i) {
    pool.positions.emplace_back(2.0 * i, 0.0, 0.0);
    pool.frame_ids.push_back(i);
    pool.times.push_back(0.1 * i);
  }
  TupleConfig config;
  config.exclude_frames = 5;
  try {
    TupleSampler sampler(pool, config);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("no training tuple"));
    EXPECT_THAT(error.what(), HasSubstr("train.tuples.positive_distance_m = 5 m"));
    EXPECT_THAT(error.what(), HasSubstr("100 frames without positive"));
  }
}

TEST(TupleSampler, NegativeThresholdBelowPositiveThresholdIsAnError) {
  const auto pool = testing::loop_frames(2, 50, 40.0);
  TupleConfig config;
  config.negative_distance_m = 4.0;
  try {
    TupleSampler sampler(pool, config);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("train.tuples.negative_distance_m (4 m) must be greater than"));
  }
}

/// A bank where the descriptor is the (normalised) position on a 3-D helix: close in
/// space means close in descriptor space, plus noise.
std::vector<float> position_bank(const data::FrameSet& pool, std::size_t dim, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<float> bank(pool.size() * dim);
  for (std::size_t i = 0; i < pool.size(); ++i) {
    double norm = 0;
    for (std::size_t j = 0; j < dim; ++j) {
      const double v = std::sin(0.05 * pool.positions[i].x() * (1 + j % 3) +
                                0.07 * pool.positions[i].y() * (j % 5)) +
                       0.3 * rng.normal();
      bank[i * dim + j] = static_cast<float>(v);
      norm += v * v;
    }
    for (std::size_t j = 0; j < dim; ++j) bank[i * dim + j] /= static_cast<float>(std::sqrt(norm));
  }
  return bank;
}

/// Two laps of 150 frames, their sampler and a 32-D position bank, shared by the mining tests.
struct LoopBank {
  data::FrameSet pool = testing::loop_frames(2, 150, 50.0);
  TupleSampler sampler{pool, testing::tuples_excluding(30)};
  std::size_t dim = 32;
  std::vector<float> values = position_bank(pool, dim, 3);
  MatrixView view() const { return {values.data(), pool.size(), dim}; }
};

TEST(Mining, MinedNegativesAreBeyondTheThresholdAndCloserThanRandomOnes) {
  const LoopBank loop;
  const auto& [pool, sampler, dim, values] = loop;
  const MatrixView bank = loop.view();
  MiningConfig config;
  const MiningState mined = mine_tuples(sampler, bank, config, 0.1, 0, Rng(5));
  ASSERT_EQ(mined.tuples.size(), sampler.anchors().size());
  double mined_sum = 0, random_sum = 0;
  Rng rng(9);
  for (std::size_t slot = 0; slot < mined.tuples.size(); ++slot) {
    const Tuple& t = mined.tuples[slot];
    ASSERT_EQ(t.anchor, sampler.anchors()[slot]);
    ASSERT_EQ(t.negatives.size(), 10u);
    // Brute-force reference: the 10 nearest negatives in descriptor space.
    std::vector<std::pair<double, std::size_t>> all;
    for (std::size_t j = 0; j < pool.size(); ++j) {
      if (sampler.distance(t.anchor, j) >= 10.0) {
        all.emplace_back(descriptor_distance(bank.row(t.anchor), bank.row(j), dim), j);
      }
    }
    std::sort(all.begin(), all.end());
    for (std::size_t n = 0; n < 10; ++n) {
      EXPECT_GT(sampler.distance(t.anchor, t.negatives[n]), 10.0);
      EXPECT_NEAR(descriptor_distance(bank.row(t.anchor), bank.row(t.negatives[n]), dim),
                  all[n].first, 1e-5);
      mined_sum += all[n].first;
    }
    for (std::size_t n : sampler.random_negatives(t.anchor, 10, rng)) {
      random_sum += descriptor_distance(bank.row(t.anchor), bank.row(n), dim);
    }
    EXPECT_LT(sampler.distance(t.anchor, t.positive), 5.0);
  }
  EXPECT_LT(mined_sum, 0.8 * random_sum);
  // Every mined tuple is hard here (noise-dominated bank), and the count is exact.
  std::size_t violating = 0;
  for (const auto& t : mined.tuples) violating += violates_margin(t, bank, 0.1) ? 1 : 0;
  EXPECT_EQ(mined.violating, violating);
  EXPECT_GT(violating, 0u);
}

TEST(Mining, NearestPositiveAndRandomShareAndDeterminism) {
  const auto pool = testing::loop_frames(2, 100, 40.0);
  const TupleSampler sampler(pool, testing::tuples_excluding(20));
  const auto values = position_bank(pool, 16, 4);
  const MatrixView bank{values.data(), pool.size(), 16};
  MiningConfig config;
  config.positive = PositiveChoice::kNearest;
  config.random_fraction = 0.3;
  const MiningState a = mine_tuples(sampler, bank, config, 0.1, 2, Rng(5));
  const MiningState b = mine_tuples(sampler, bank, config, 0.1, 2, Rng(5));
  for (std::size_t slot = 0; slot < a.tuples.size(); ++slot) {
    const Tuple& t = a.tuples[slot];
    EXPECT_EQ(t.negatives, b.tuples[slot].negatives);
    double best = 1e9;
    for (std::size_t p : sampler.positives(t.anchor))
      best = std::min(best, descriptor_distance(bank.row(t.anchor), bank.row(p), 16));
    EXPECT_DOUBLE_EQ(descriptor_distance(bank.row(t.anchor), bank.row(t.positive), 16), best);
    ASSERT_EQ(t.negatives.size(), 10u);
    const std::set<std::size_t> unique(t.negatives.begin(), t.negatives.end());
    EXPECT_EQ(unique.size(), 10u);
    for (std::size_t n : t.negatives) EXPECT_TRUE(sampler.is_negative(t.anchor, n));
  }
  EXPECT_EQ(a.epoch, 2);
}

TEST(Mining, SemiHardNegativesAreTheNearestFartherThanThePositive) {
  LoopBank loop;
  auto& [pool, sampler, dim, values] = loop;
  const MatrixView bank = loop.view();
  MiningConfig config;
  // Random positives do not depend on the bank: the positives of the first anchors are
  // moved opposite them (distance 2, the largest), so that every negative lies below
  // the positive and the selection is completed from below alone.
  const MiningState before = mine_tuples(sampler, bank, config, 0.1, 0, Rng(5));
  for (std::size_t slot = 0; slot < 3; ++slot) {
    const Tuple& t = before.tuples[slot * 40];
    for (std::size_t j = 0; j < dim; ++j)
      values[t.positive * dim + j] = -values[t.anchor * dim + j];
  }
  config.negative = NegativeChoice::kSemiHard;
  const MiningState semi = mine_tuples(sampler, bank, config, 0.1, 0, Rng(5));
  config.negative = NegativeChoice::kHardest;
  const MiningState hardest = mine_tuples(sampler, bank, config, 0.1, 0, Rng(5));
  ASSERT_EQ(semi.tuples.size(), sampler.anchors().size());
  std::size_t completed_from_below = 0;
  for (std::size_t slot = 0; slot < semi.tuples.size(); ++slot) {
    const Tuple& t = semi.tuples[slot];
    // The same random positive as hardest mining draws (same per-anchor stream).
    ASSERT_EQ(t.positive, hardest.tuples[slot].positive);
    const double d_pos = descriptor_distance(bank.row(t.anchor), bank.row(t.positive), dim);
    // Brute-force reference: negatives beyond d_pos ascending, then the rest descending.
    std::vector<std::pair<double, std::size_t>> above, below;
    for (std::size_t j = 0; j < pool.size(); ++j) {
      if (!sampler.is_negative(t.anchor, j)) continue;
      const double d = descriptor_distance(bank.row(t.anchor), bank.row(j), dim);
      (d > d_pos ? above : below).emplace_back(d, j);
    }
    std::sort(above.begin(), above.end());
    std::sort(below.rbegin(), below.rend());
    if (above.size() < 10) ++completed_from_below;
    above.insert(above.end(), below.begin(), below.end());
    ASSERT_EQ(t.negatives.size(), 10u);
    for (std::size_t n = 0; n < 10; ++n) {
      EXPECT_TRUE(sampler.is_negative(t.anchor, t.negatives[n]));
      EXPECT_NEAR(descriptor_distance(bank.row(t.anchor), bank.row(t.negatives[n]), dim),
                  above[n].first, 1e-5)
          << "anchor " << t.anchor << ", negative " << n;
    }
  }
  // Both kinds of anchor were checked: enough negatives beyond the positive, and too few.
  EXPECT_GT(completed_from_below, 0u);
  EXPECT_LT(completed_from_below, semi.tuples.size());
  // Semi-hard tuples are easier than the hardest ones: fewer violate the margin.
  EXPECT_LT(semi.violating, hardest.violating);
}

TEST(Mining, Schedule) {
  MiningConfig config;  // paper: epoch 0 and every 2nd
  EXPECT_TRUE(mining_due(config, 0));
  EXPECT_FALSE(mining_due(config, 1));
  EXPECT_TRUE(mining_due(config, 2));
  EXPECT_TRUE(mining_due(config, 48));
  config.first_epoch = 3;
  config.every = 5;
  EXPECT_FALSE(mining_due(config, 0));
  EXPECT_TRUE(mining_due(config, 3));
  EXPECT_TRUE(mining_due(config, 8));
  config.enabled = false;
  EXPECT_FALSE(mining_due(config, 3));
}

TEST(EpochPlan, ShufflesAnchorsAndRotatesOnlyTheAnchor) {
  const auto pool = testing::loop_frames(2, 100, 40.0);
  const TupleSampler sampler(pool, testing::tuples_excluding(20));
  AugmentConfig augment;
  Rng rng(3);
  const EpochPlan plan = plan_epoch(sampler, MiningState{}, augment, 0, rng);
  ASSERT_EQ(plan.tuples.size(), sampler.anchors().size());
  std::vector<std::size_t> anchors;
  for (const auto& t : plan.tuples) anchors.push_back(t.anchor);
  EXPECT_NE(anchors, sampler.anchors());
  std::sort(anchors.begin(), anchors.end());
  EXPECT_EQ(anchors, sampler.anchors());
  double yaw_sum = 0;
  for (const auto& yaw : plan.yaw_rad) {
    ASSERT_EQ(yaw.size(), 12u);
    EXPECT_GE(yaw[0], 0.0);
    EXPECT_LT(yaw[0], 2 * M_PI);
    yaw_sum += yaw[0];
    for (std::size_t i = 1; i < yaw.size(); ++i) EXPECT_EQ(yaw[i], 0.0);
  }
  EXPECT_NEAR(yaw_sum / static_cast<double>(plan.yaw_rad.size()), M_PI, 0.4);
  EXPECT_EQ(plan.steps(6), (plan.tuples.size() + 5) / 6);
  const auto images = plan.step_images(1, 6);
  ASSERT_EQ(images.size(), 6u * 12u);
  EXPECT_EQ(images[0].frame, plan.tuples[6].anchor);
  EXPECT_EQ(images[1].frame, plan.tuples[6].positive);
  EXPECT_EQ(images[2].frame, plan.tuples[6].negatives[0]);
  // Same rng state, same plan: what resume relies on.
  Rng again(3);
  const EpochPlan replay = plan_epoch(sampler, MiningState{}, augment, 0, again);
  EXPECT_EQ(replay.tuples[17].negatives, plan.tuples[17].negatives);
  EXPECT_EQ(replay.yaw_rad[17], plan.yaw_rad[17]);
}

TEST(Validation, SplitTargetsAndRecallAgainstBruteForce) {
  const auto frames = testing::loop_frames(3, 80, 40.0);
  const TrainSplit split = split_frames(frames.size(), 0.25);
  EXPECT_EQ(split.pool, 180u);
  EXPECT_EQ(split.validation(), 60u);
  EXPECT_EQ(split_frames(100, 0.0).pool, 100u);
  data::FrameSet db, queries;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto& set = i < split.pool ? db : queries;
    set.positions.push_back(frames.positions[i]);
    set.frame_ids.push_back(frames.frame_ids[i]);
    set.times.push_back(frames.times[i]);
  }
  const auto targets = validation_targets(queries, db, 5.0, false, 10);
  EXPECT_EQ(targets.with_positive(), 60u);
  // Query 0 (frame 180) may not see frames 170..179.
  EXPECT_EQ(targets.candidates_excluded[0].size(), 10u);
  // Descriptors = positions: retrieval is perfect; a shuffled database breaks it.
  std::vector<float> q(60 * 3), d(180 * 3);
  for (std::size_t i = 0; i < 60; ++i)
    for (int j = 0; j < 3; ++j) q[i * 3 + j] = static_cast<float>(queries.positions[i][j]);
  for (std::size_t i = 0; i < 180; ++i)
    for (int j = 0; j < 3; ++j) d[i * 3 + j] = static_cast<float>(db.positions[i][j]);
  EXPECT_DOUBLE_EQ(recall_at_1({q.data(), 60, 3}, {d.data(), 180, 3}, targets), 1.0);
  std::vector<float> shuffled = d;
  std::rotate(shuffled.begin(), shuffled.begin() + 3 * 40, shuffled.end());
  EXPECT_LT(recall_at_1({q.data(), 60, 3}, {shuffled.data(), 180, 3}, targets), 0.2);
  ValidationTargets none;
  none.positives.resize(60);
  none.candidates_excluded.resize(60);
  EXPECT_EQ(recall_at_1({q.data(), 60, 3}, {d.data(), 180, 3}, none), -1.0);
}

}  // namespace
}  // namespace lidarpr::train

#include "config/experiment_config.h"

namespace lidarpr::train {
namespace {

TEST(TrainConfig, DefaultsAreThePapersProtocol) {
  const ExperimentConfig config;
  const TrainConfig& t = config.train;
  EXPECT_EQ(config.seed, 1024u);
  EXPECT_EQ(t.data.sequences, std::vector<std::string>{"00"});
  EXPECT_EQ(t.data.frames, 3000);
  EXPECT_DOUBLE_EQ(t.tuples.positive_distance_m, 5.0);
  EXPECT_DOUBLE_EQ(t.tuples.negative_distance_m, 10.0);
  EXPECT_EQ(t.tuples.negatives, 10);
  EXPECT_TRUE(t.mining.enabled);
  EXPECT_EQ(t.mining.first_epoch, 0);
  EXPECT_EQ(t.mining.every, 2);
  EXPECT_EQ(t.mining.positive, PositiveChoice::kRandom);
  EXPECT_TRUE(t.augment.rotation);
  EXPECT_FALSE(t.augment.rotate_all);
  EXPECT_DOUBLE_EQ(t.augment.rotation_min_rad, 0.0);
  EXPECT_DOUBLE_EQ(t.augment.rotation_max_rad, 2 * M_PI);
  EXPECT_DOUBLE_EQ(t.optimizer.lora.lr, 1e-5);
  EXPECT_DOUBLE_EQ(t.optimizer.lora.weight_decay, 0.04);
  EXPECT_DOUBLE_EQ(t.optimizer.head.lr, 1e-3);
  EXPECT_DOUBLE_EQ(t.optimizer.head.weight_decay, 0.001);
  EXPECT_EQ(t.epochs, 50);
  EXPECT_EQ(t.batch_tuples, 6);
}

}  // namespace
}  // namespace lidarpr::train
