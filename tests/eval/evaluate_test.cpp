#include "eval/evaluate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "core/error.h"
#include "eval/eval_fixtures.h"

namespace lidarpr::eval {
namespace {

using testing::BankOptions;
using ::testing::HasSubstr;
using testing::make_bank;

struct Reference {
  std::int64_t match_id = -1;
  bool has_positive = false;
  bool correct = false;
};

/// Squared L2 between query row q and database row r, in double precision.
double squared_distance(const bank::DescriptorBank& queries, std::size_t q,
                        const bank::DescriptorBank& db, std::size_t r) {
  double d = 0;
  for (std::size_t j = 0; j < db.descriptors.dim; ++j) {
    const double diff = double(queries.descriptors.row(q)[j]) - db.descriptors.row(r)[j];
    d += diff * diff;
  }
  return d;
}

/// Naive per-query evaluation: brute force over the rows `eligible` allows.
Reference naive(const bank::DescriptorBank& queries, std::size_t q, const bank::DescriptorBank& db,
                const std::function<bool(std::size_t)>& eligible, double tau) {
  Reference ref;
  double best = 1e300;
  std::size_t best_row = 0;
  const Eigen::Vector3d p = queries.poses[q].translation();
  for (std::size_t r = 0; r < db.size(); ++r) {
    if (!eligible(r)) continue;
    const double d = squared_distance(queries, q, db, r);
    if (d < best) {
      best = d;
      best_row = r;
    }
    if ((db.poses[r].translation() - p).norm() < tau) ref.has_positive = true;
  }
  if (best < 1e300) {
    ref.match_id = db.frame_ids[best_row];
    ref.correct = (db.poses[best_row].translation() - p).norm() < tau;
  }
  return ref;
}

void expect_matches_reference(const EvaluationResult& result, const bank::DescriptorBank& queries,
                              const bank::DescriptorBank& db,
                              const std::function<bool(std::size_t, std::size_t)>& eligible) {
  ASSERT_FALSE(result.outcomes.empty());
  for (std::size_t i = 0; i < result.outcomes.size(); ++i) {
    const std::size_t q = result.query_rows[i];
    const Reference ref = naive(
        queries, q, db, [&](std::size_t r) { return eligible(q, r); }, 5.0);
    const QueryOutcome& o = result.outcomes[i];
    EXPECT_EQ(o.match_id, ref.match_id) << "query row " << q;
    EXPECT_EQ(o.has_positive, ref.has_positive) << "query row " << q;
    EXPECT_EQ(o.correct, ref.correct) << "query row " << q;
  }
}

EvalConfig config_for(Regime regime) {
  EvalConfig config;
  config.regime = regime;
  config.plots = false;
  config.pr_points = 50;
  return config;
}

TEST(Evaluate, IntraSplitEqualsNaiveReference) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split["synthetic"] = 200;
  config.intra.gap_frames = 10;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.database_size, 200u);
  EXPECT_EQ(result.outcomes.size(), 190u);
  EXPECT_EQ(result.query_rows.front(), 210u);
  EXPECT_EQ(result.dimension, 16u);
  EXPECT_TRUE(bank.meta.normalized);
  expect_matches_reference(result, bank, bank, [](std::size_t, std::size_t r) { return r < 200; });
  // The second lap revisits the first: every query has a positive, most are found.
  EXPECT_EQ(result.metrics.queries_with_positive, 190u);
  EXPECT_GT(result.metrics.recall_at[0].recall, 0.9);
  EXPECT_GE(result.metrics.recall_at[2].recall, result.metrics.recall_at[0].recall);
}

TEST(Evaluate, IntraFallsBackToSplitFraction) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split_fraction = 0.75;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.database_size, 300u);
  EXPECT_EQ(result.outcomes.size(), 100u);
}

TEST(Evaluate, IntraSplitBeyondSequenceNamesTheKey) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split["synthetic"] = 400;
  try {
    evaluate(bank, nullptr, config);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("eval.intra.split.synthetic"));
    EXPECT_THAT(error.what(), HasSubstr("400 frames"));
  }
}

TEST(Evaluate, InterWithStridesEqualsNaiveReference) {
  bank::DescriptorBank database = make_bank({});
  BankOptions other;
  other.seed = 99;  // same places, different descriptor noise
  other.sequence = "session2";
  bank::DescriptorBank queries = make_bank(other);
  EvalConfig config = config_for(Regime::kInter);
  config.inter.database_stride = 2;
  config.inter.query_stride = 3;
  const EvaluationResult result = evaluate(queries, &database, config);
  EXPECT_EQ(result.database_size, 200u);
  EXPECT_EQ(result.outcomes.size(), 134u);
  EXPECT_EQ(result.database_sequence, "synthetic");
  expect_matches_reference(result, queries, database,
                           [](std::size_t, std::size_t r) { return r % 2 == 0; });
  EXPECT_GT(result.metrics.recall_at[0].recall, 0.9);
}

TEST(Evaluate, InterBanksOfAnotherModelAreRefused) {
  bank::DescriptorBank database = make_bank({});
  bank::DescriptorBank queries = make_bank({});
  database.meta.checkpoint_checksum = "00000000000000c1";
  queries.meta.checkpoint_checksum = "00000000000000c2";
  try {
    evaluate(queries, &database, config_for(Regime::kInter));
    FAIL() << "banks of two checkpoints were compared";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("the database bank was made by another model than the "
                                        "query bank: checkpoint checksum '00000000000000c1' (the "
                                        "queries: '00000000000000c2')"));
  }
}

TEST(Evaluate, InterWithoutDatabaseBankFails) {
  bank::DescriptorBank bank = make_bank({});
  try {
    evaluate(bank, nullptr, config_for(Regime::kInter));
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("needs a database bank"));
  }
}

TEST(Evaluate, DimensionMismatchFails) {
  bank::DescriptorBank a = make_bank({});
  BankOptions wide;
  wide.dim = 8;
  bank::DescriptorBank b = make_bank(wide);
  try {
    evaluate(a, &b, config_for(Regime::kInter));
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("dimension 16 but database descriptors 8"));
  }
}

TEST(Evaluate, TimeWindowEqualsNaivePerQueryReference) {
  bank::DescriptorBank bank = make_bank({});  // 40 s at 10 Hz, one lap per 20 s
  EvalConfig config = config_for(Regime::kTimeWindow);
  config.time_window.gap_s = 5.0;
  config.time_window.length_s = 22.0;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  const auto& t = bank.timestamps;
  auto eligible = [&](std::size_t q, std::size_t r) {
    return r < q && t[r] >= t[q] - 5.0 - 22.0 && t[r] <= t[q] - 5.0;
  };
  expect_matches_reference(result, bank, bank, eligible);
  // Frames of the first 5 s have an empty window.
  EXPECT_NEAR(double(result.skipped_queries), 50.0, 1.0);
  EXPECT_EQ(result.outcomes.size() + result.skipped_queries, 400u);
  // In the first lap nothing is revisited; in the second everything is.
  std::size_t with_positive = 0;
  for (const auto& o : result.outcomes) with_positive += o.has_positive;
  EXPECT_EQ(result.metrics.queries_with_positive, with_positive);
  EXPECT_GT(with_positive, 150u);
  EXPECT_LT(with_positive, 260u);
}

TEST(Evaluate, TimeWindowWithoutLengthSearchesAllOlderFrames) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kTimeWindow);
  config.time_window.gap_s = 0.0;
  config.time_window.length_s = 0.0;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.skipped_queries, 1u);  // frame 0 has no older frame
  expect_matches_reference(result, bank, bank, [](std::size_t q, std::size_t r) { return r < q; });
}

TEST(Evaluate, TimeWindowGapFramesAndFirstQuery) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kTimeWindow);
  config.time_window.gap_s = 0.0;
  config.time_window.gap_frames = 50;
  config.time_window.first_query = 150;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  // Rows 0..149 are database only; every later row has rows 0..q-51 to search.
  ASSERT_EQ(result.outcomes.size(), 250u);
  EXPECT_EQ(result.query_rows.front(), 150u);
  EXPECT_EQ(result.skipped_queries, 0u);
  EXPECT_EQ(result.outcomes.front().database_size, 100u);
  expect_matches_reference(result, bank, bank,
                           [](std::size_t q, std::size_t r) { return r + 50 < q; });
  // The stricter bound holds: 10 s at 10 Hz excludes 100 frames, more than gap_frames.
  config.time_window.gap_s = 10.0;
  const EvaluationResult timed = evaluate(bank, nullptr, config);
  const auto& t = bank.timestamps;
  expect_matches_reference(timed, bank, bank, [&](std::size_t q, std::size_t r) {
    return r + 50 < q && t[r] <= t[q] - 10.0;
  });
  EXPECT_EQ(timed.outcomes.front().database_size, 51u);  // rows with t <= 15.0 - 10.0
  config.time_window.first_query = 400;
  try {
    evaluate(bank, nullptr, config);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("first_query 400 leaves no queries"));
  }
}

/// LoGG3D-Net's counting (evaluation/eval_sequence.py), written from its text over a brute
/// force top-1: an accepted top-1 within the revisit radius is a TP, one beyond the
/// not-revisit radius a FP, one in between nothing; a rejected query is a FN when its
/// database holds a revisit, else a TN.
struct Counts {
  std::size_t tp = 0, fp = 0, fn = 0, tn = 0;
};

Counts logg3d_counts(const bank::DescriptorBank& bank, const std::vector<std::size_t>& query_rows,
                     const std::function<bool(std::size_t, std::size_t)>& eligible,
                     double threshold, double revisit_m, double not_revisit_m) {
  Counts c;
  for (std::size_t q : query_rows) {
    double best = 1e300, best_metres = 0;
    bool revisit = false;
    const Eigen::Vector3d p = bank.poses[q].translation();
    for (std::size_t r = 0; r < bank.size(); ++r) {
      if (!eligible(q, r)) continue;
      const double d = squared_distance(bank, q, bank, r);
      const double metres = (bank.poses[r].translation() - p).norm();
      if (metres < revisit_m) revisit = true;
      if (d < best) {
        best = d;
        best_metres = metres;
      }
    }
    if (best < threshold) {
      if (best_metres < revisit_m) {
        ++c.tp;
      } else if (best_metres > not_revisit_m) {
        ++c.fp;
      }
    } else if (revisit) {
      ++c.fn;
    } else {
      ++c.tn;
    }
  }
  return c;
}

TEST(Evaluate, NeutralZoneCountsAsLogg3dNetDoes) {
  BankOptions options;
  options.noise = 0.35;  // enough confusion that some top-1s land 3-20 m away
  bank::DescriptorBank bank = make_bank(options);
  EvalConfig config = config_for(Regime::kTimeWindow);
  config.time_window.gap_s = 5.0;
  config.positive_distance = 3.0;
  config.negative_distance = 20.0;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  const auto& t = bank.timestamps;
  auto eligible = [&](std::size_t q, std::size_t r) { return r < q && t[r] <= t[q] - 5.0; };
  std::size_t neutral = 0;
  for (const auto& o : result.outcomes) neutral += o.neutral;
  EXPECT_GT(neutral, 10u) << "the bank does not exercise the neutral zone";
  std::size_t compared = 0;
  for (const PrPoint& point : result.metrics.loop_closure.points) {
    const Counts ref = logg3d_counts(bank, result.query_rows, eligible, point.threshold, 3.0, 20.0);
    EXPECT_EQ(point.tp, ref.tp) << "threshold " << point.threshold;
    EXPECT_EQ(point.fp, ref.fp) << "threshold " << point.threshold;
    EXPECT_EQ(point.fn, ref.fn) << "threshold " << point.threshold;
    EXPECT_EQ(point.tn, ref.tn) << "threshold " << point.threshold;
    ++compared;
  }
  EXPECT_GT(compared, 10u);
  // Without the neutral zone the same matches are false positives.
  config.negative_distance = 0.0;
  const PrPoint all = evaluate(bank, nullptr, config).metrics.loop_closure.points.back();
  const PrPoint zoned = result.metrics.loop_closure.points.back();
  EXPECT_EQ(all.fp, zoned.fp + neutral);
  EXPECT_EQ(all.tp, zoned.tp);
}

TEST(Evaluate, GroundTruthPairsAreEveryEligibleRevisit) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kMap);
  config.map.exclude_seconds = 0.0;
  config.map.exclude_frames = 30;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  std::vector<GroundTruthPair> expected;
  for (std::size_t q = 0; q < bank.size(); ++q) {
    for (std::size_t r = 0; r < bank.size(); ++r) {
      if ((r > q ? r - q : q - r) <= 30) continue;
      const double metres = (bank.poses[r].translation() - bank.poses[q].translation()).norm();
      if (metres < 5.0) expected.push_back({bank.frame_ids[q], bank.frame_ids[r], metres});
    }
  }
  ASSERT_EQ(result.ground_truth.size(), expected.size());
  EXPECT_GT(expected.size(), 400u);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(result.ground_truth[i].query_id, expected[i].query_id) << i;
    EXPECT_EQ(result.ground_truth[i].database_id, expected[i].database_id) << i;
    EXPECT_NEAR(result.ground_truth[i].distance_m, expected[i].distance_m, 1e-9) << i;
  }
}

TEST(Evaluate, TimeRegimesRejectUnsortedTimestamps) {
  bank::DescriptorBank bank = make_bank({});
  std::swap(bank.timestamps[10], bank.timestamps[11]);
  for (Regime regime : {Regime::kTimeWindow, Regime::kMap}) {
    try {
      evaluate(bank, nullptr, config_for(regime));
      FAIL() << "expected an error";
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr("frame 11 (id 32)"));
    }
  }
}

TEST(Evaluate, MapLeaveOneOutEqualsNaiveReference) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kMap);
  config.map.exclude_seconds = 3.0;
  config.map.exclude_frames = 40;  // wider than 3 s = 30 frames: frames win
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.outcomes.size(), 400u);
  auto eligible = [](std::size_t q, std::size_t r) { return (r > q ? r - q : q - r) > 40; };
  expect_matches_reference(result, bank, bank, eligible);
  EXPECT_EQ(result.outcomes[200].database_size, 400u - 81u);
  EXPECT_GT(result.metrics.recall_at[0].recall, 0.9);
}

TEST(Evaluate, MapExcludingEverythingFails) {
  bank::DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kMap);
  config.map.exclude_seconds = 1000.0;
  EXPECT_THROW(evaluate(bank, nullptr, config), Error);
}

TEST(Evaluate, PlanarDistanceIgnoresHeight) {
  bank::DescriptorBank bank = make_bank({});
  for (std::size_t i = 200; i < 400; ++i) bank.poses[i].translation().z() += 100.0;
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split["synthetic"] = 200;
  EXPECT_EQ(evaluate(bank, nullptr, config).metrics.queries_with_positive, 0u);
  config.planar = true;
  EXPECT_EQ(evaluate(bank, nullptr, config).metrics.queries_with_positive, 200u);
}

}  // namespace
}  // namespace lidarpr::eval
