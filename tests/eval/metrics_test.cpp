#include "eval/metrics.h"

#include <gtest/gtest.h>

namespace lidarpr::eval {
namespace {

QueryOutcome outcome(std::int64_t id, bool has_positive, bool correct, float distance,
                     int first_correct_rank, std::size_t database_size = 100) {
  QueryOutcome o;
  o.query_id = id;
  o.match_id = id + 1000;
  o.has_positive = has_positive;
  o.correct = correct;
  o.distance = distance;
  o.first_correct_rank = first_correct_rank;
  o.database_size = database_size;
  return o;
}

/// q2 has no positive and is matched (wrongly): the case where the protocols differ.
std::vector<QueryOutcome> toy() {
  return {outcome(0, true, true, 0.1f, 0), outcome(1, true, false, 0.2f, 2),
          outcome(2, false, false, 0.3f, -1), outcome(3, true, true, 0.4f, 0),
          outcome(4, true, false, 0.5f, -1)};
}

TEST(Metrics, PaperProtocolSkipsQueriesWithoutPositive) {
  const PrPoint p = count_at(toy(), 0.35, Protocol::kPaper);
  EXPECT_EQ(p.tp, 1u);  // q0
  EXPECT_EQ(p.fp, 1u);  // q1; q2 is skipped
  EXPECT_EQ(p.fn, 1u);  // q3 rejected but correct; q4 rejected and wrong counts nowhere
  EXPECT_EQ(p.tn, 0u);
  EXPECT_DOUBLE_EQ(p.precision, 0.5);
  EXPECT_DOUBLE_EQ(p.recall, 0.5);
}

TEST(Metrics, LoopClosureProtocolCountsEveryQuery) {
  const PrPoint p = count_at(toy(), 0.35, Protocol::kLoopClosure);
  EXPECT_EQ(p.tp, 1u);  // q0
  EXPECT_EQ(p.fp, 2u);  // q1 and q2 (accepted without any positive)
  EXPECT_EQ(p.fn, 2u);  // q3, q4 rejected with a positive
  EXPECT_EQ(p.tn, 0u);
  EXPECT_DOUBLE_EQ(p.precision, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(p.recall, 1.0 / 3.0);

  const PrPoint low = count_at(toy(), 0.25, Protocol::kLoopClosure);
  EXPECT_EQ(low.tn, 1u);  // q2 rejected without a positive
  EXPECT_EQ(low.fn, 2u);
}

TEST(Metrics, NothingAcceptedHasPrecisionOneRecallZero) {
  for (Protocol protocol : {Protocol::kPaper, Protocol::kLoopClosure}) {
    const PrPoint p = count_at(toy(), 0.05, protocol);
    EXPECT_EQ(p.tp + p.fp, 0u);
    EXPECT_DOUBLE_EQ(p.precision, 1.0);
    EXPECT_DOUBLE_EQ(p.recall, 0.0);
    EXPECT_DOUBLE_EQ(p.f1, 0.0);
  }
}

TEST(Metrics, HandComputedCurvesOfBothProtocols) {
  const std::vector<double> thresholds = {0.05, 0.15, 0.25, 0.35, 0.45, 0.55};
  const PrCurve paper = pr_curve(toy(), thresholds, Protocol::kPaper);
  ASSERT_EQ(paper.points.size(), 6u);
  EXPECT_NEAR(paper.best.f1, 0.8, 1e-12);  // t = 0.45: P 2/3, R 1
  EXPECT_DOUBLE_EQ(paper.best.threshold, 0.45);
  EXPECT_NEAR(paper.auc, 0.5 + 0.5 * (0.5 + 2.0 / 3.0) / 2.0, 1e-12);

  const PrCurve loop = pr_curve(toy(), thresholds, Protocol::kLoopClosure);
  EXPECT_NEAR(loop.best.f1, 4.0 / 7.0, 1e-12);
  const double auc =
      0.25 + (1.0 / 12.0) * 0.75 + (1.0 / 3.0) * (1.0 / 3.0 + 0.5) / 2.0 + (1.0 / 3.0) * 0.9 / 2.0;
  EXPECT_NEAR(loop.auc, auc, 1e-12);
}

TEST(Metrics, RecallAtKCountsOnlyQueriesWithPositive) {
  const Metrics m = compute_metrics(toy(), {1, 5}, 10);
  EXPECT_EQ(m.queries, 5u);
  EXPECT_EQ(m.queries_with_positive, 4u);
  ASSERT_EQ(m.recall_at.size(), 2u);
  EXPECT_DOUBLE_EQ(m.recall_at[0].recall, 0.5);   // q0, q3
  EXPECT_DOUBLE_EQ(m.recall_at[1].recall, 0.75);  // + q1 at rank 2
  EXPECT_DOUBLE_EQ(m.recall_at_1_percent, 0.5);   // 1% of 100 = top-1
  auto bigger = toy();
  for (auto& o : bigger) o.database_size = 300;  // 1% = top-3
  EXPECT_DOUBLE_EQ(compute_metrics(bigger, {1}, 10).recall_at_1_percent, 0.75);
}

TEST(Metrics, ThresholdsSpanTheObservedRangeAndAcceptEverythingLast) {
  const auto t = pr_thresholds(toy(), 5);
  ASSERT_EQ(t.size(), 5u);
  EXPECT_NEAR(t[0], 0.1, 1e-7);
  EXPECT_NEAR(t[2], 0.3, 1e-7);
  EXPECT_GT(t[4], 0.5f);
  EXPECT_EQ(count_at(toy(), t[4], Protocol::kLoopClosure).tp +
                count_at(toy(), t[4], Protocol::kLoopClosure).fp,
            5u);
  EXPECT_TRUE(pr_thresholds({}, 5).empty());
}

TEST(Metrics, AucOfAPerfectRankingIsOne) {
  std::vector<QueryOutcome> outcomes;
  for (int i = 0; i < 10; ++i)
    outcomes.push_back(outcome(i, true, i < 5, 0.1f * i, i < 5 ? 0 : -1));
  const Metrics m = compute_metrics(outcomes, {1}, 200);
  EXPECT_NEAR(m.paper.best.f1, 1.0, 1e-12);
  EXPECT_NEAR(m.paper.auc, 1.0, 1e-12);
}

TEST(Metrics, OnePercentK) {
  EXPECT_EQ(one_percent_k(0), 1u);
  EXPECT_EQ(one_percent_k(149), 1u);
  EXPECT_EQ(one_percent_k(150), 2u);
  EXPECT_EQ(one_percent_k(3000), 30u);
}

}  // namespace
}  // namespace lidarpr::eval
