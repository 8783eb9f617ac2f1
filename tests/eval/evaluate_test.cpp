#include "eval/evaluate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>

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

/// Naive per-query evaluation: brute force over the rows `eligible` allows.
Reference naive(const DescriptorBank& queries, std::size_t q, const DescriptorBank& db,
                const std::function<bool(std::size_t)>& eligible, double tau) {
  Reference ref;
  double best = 1e300;
  std::size_t best_row = 0;
  const Eigen::Vector3d p = queries.poses[q].translation();
  for (std::size_t r = 0; r < db.size(); ++r) {
    if (!eligible(r)) continue;
    double d = 0;
    for (std::size_t j = 0; j < db.descriptors.dim; ++j) {
      const double diff = double(queries.descriptors.row(q)[j]) - db.descriptors.row(r)[j];
      d += diff * diff;
    }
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

void expect_matches_reference(const EvaluationResult& result, const DescriptorBank& queries,
                              const DescriptorBank& db,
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
  DescriptorBank bank = make_bank({});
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
  DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split_fraction = 0.75;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.database_size, 300u);
  EXPECT_EQ(result.outcomes.size(), 100u);
}

TEST(Evaluate, IntraSplitBeyondSequenceNamesTheKey) {
  DescriptorBank bank = make_bank({});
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
  DescriptorBank database = make_bank({});
  BankOptions other;
  other.seed = 99;  // same places, different descriptor noise
  other.sequence = "session2";
  DescriptorBank queries = make_bank(other);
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

TEST(Evaluate, InterWithoutDatabaseBankFails) {
  DescriptorBank bank = make_bank({});
  try {
    evaluate(bank, nullptr, config_for(Regime::kInter));
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("needs a database bank"));
  }
}

TEST(Evaluate, DimensionMismatchFails) {
  DescriptorBank a = make_bank({});
  BankOptions wide;
  wide.dim = 8;
  DescriptorBank b = make_bank(wide);
  try {
    evaluate(a, &b, config_for(Regime::kInter));
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("dimension 16 but database descriptors 8"));
  }
}

TEST(Evaluate, TimeWindowEqualsNaivePerQueryReference) {
  DescriptorBank bank = make_bank({});  // 40 s at 10 Hz, one lap per 20 s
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
  DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kTimeWindow);
  config.time_window.gap_s = 0.0;
  config.time_window.length_s = 0.0;
  const EvaluationResult result = evaluate(bank, nullptr, config);
  EXPECT_EQ(result.skipped_queries, 1u);  // frame 0 has no older frame
  expect_matches_reference(result, bank, bank, [](std::size_t q, std::size_t r) { return r < q; });
}

TEST(Evaluate, TimeRegimesRejectUnsortedTimestamps) {
  DescriptorBank bank = make_bank({});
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
  DescriptorBank bank = make_bank({});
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
  DescriptorBank bank = make_bank({});
  EvalConfig config = config_for(Regime::kMap);
  config.map.exclude_seconds = 1000.0;
  EXPECT_THROW(evaluate(bank, nullptr, config), Error);
}

TEST(Evaluate, PlanarDistanceIgnoresHeight) {
  DescriptorBank bank = make_bank({});
  for (std::size_t i = 200; i < 400; ++i) bank.poses[i].translation().z() += 100.0;
  EvalConfig config = config_for(Regime::kIntra);
  config.intra.split["synthetic"] = 200;
  EXPECT_EQ(evaluate(bank, nullptr, config).metrics.queries_with_positive, 0u);
  config.planar = true;
  EXPECT_EQ(evaluate(bank, nullptr, config).metrics.queries_with_positive, 200u);
}

}  // namespace
}  // namespace lidarpr::eval
