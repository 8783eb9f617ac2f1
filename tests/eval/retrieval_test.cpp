#include "eval/retrieval.h"

#include <faiss/Index.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "bank/descriptors.h"
#include "core/error.h"
#include "core/rng.h"

namespace lidarpr::eval {
namespace {

using ::testing::HasSubstr;

bank::DescriptorMatrix random_matrix(std::size_t rows, std::size_t dim, std::uint64_t seed) {
  Rng rng(seed);
  bank::DescriptorMatrix m(rows, dim);
  for (float& v : m.values) v = static_cast<float>(rng.normal());
  bank::l2_normalize(m);
  return m;
}

MatrixView view(const bank::DescriptorMatrix& m) {
  return {m.values.data(), m.rows, m.dim};
}

/// Slow reference: every allowed row, squared L2 in double, sorted.
std::vector<std::pair<double, std::int64_t>> brute_force(const bank::DescriptorMatrix& db,
                                                         const float* query,
                                                         const RowRanges& allowed, std::size_t k) {
  std::vector<std::pair<double, std::int64_t>> all;
  for (std::size_t r = 0; r < db.rows; ++r) {
    if (!allowed.contains(r)) continue;
    double d = 0;
    for (std::size_t j = 0; j < db.dim; ++j) {
      const double diff = double(query[j]) - db.row(r)[j];
      d += diff * diff;
    }
    all.emplace_back(d, static_cast<std::int64_t>(r));
  }
  std::sort(all.begin(), all.end());
  all.resize(std::min(all.size(), k));
  return all;
}

void expect_equal(const Neighbours& got, std::size_t q,
                  const std::vector<std::pair<double, std::int64_t>>& want, std::size_t k) {
  for (std::size_t rank = 0; rank < k; ++rank) {
    if (rank >= want.size()) {
      EXPECT_EQ(got.label(q, rank), -1) << "query " << q << " rank " << rank;
      EXPECT_EQ(got.distance(q, rank), std::numeric_limits<float>::infinity());
      continue;
    }
    EXPECT_NEAR(got.distance(q, rank), want[rank].first, 1e-4) << "query " << q << " rank " << rank;
    // Labels agree unless two candidates are (numerically) tied.
    const bool tied = rank + 1 < want.size() && want[rank + 1].first - want[rank].first < 1e-5;
    if (!tied) {
      EXPECT_EQ(got.label(q, rank), want[rank].second) << "query " << q << " rank " << rank;
    }
  }
}

TEST(Retrieval, FlatIndexEqualsBruteForce) {
  const auto db = random_matrix(500, 32, 1);
  const auto queries = random_matrix(60, 32, 2);
  const auto index = build_index(view(db), "Flat");
  const std::size_t k = 7;
  const Neighbours got = search_index(*index, view(queries), k);
  ASSERT_EQ(got.queries, 60u);
  for (std::size_t q = 0; q < queries.rows; ++q) {
    expect_equal(got, q, brute_force(db, queries.row(q), RowRanges::one(0, db.rows), k), k);
  }
}

TEST(Retrieval, MoreNeighboursThanRowsAreEmptySlots) {
  const auto db = random_matrix(3, 8, 3);
  const auto index = build_index(view(db), "Flat");
  const Neighbours got = search_index(*index, view(db), 5);
  EXPECT_EQ(got.label(0, 0), 0);
  EXPECT_EQ(got.label(0, 3), -1);
  EXPECT_EQ(got.distance(0, 4), std::numeric_limits<float>::infinity());
}

TEST(Retrieval, ApproximateFactoryStringIsAccepted) {
  const auto db = random_matrix(400, 16, 4);
  const auto index = build_index(view(db), "IVF4,Flat");
  EXPECT_EQ(index->ntotal, 400);
  const Neighbours got = search_index(*index, view(db), 1);
  // nprobe 1 may miss, but a row usually finds itself in its own cell.
  std::size_t self = 0;
  for (std::size_t q = 0; q < db.rows; ++q) self += got.label(q, 0) == std::int64_t(q);
  EXPECT_GT(self, 390u);
}

TEST(Retrieval, BadFactoryStringNamesIt) {
  const auto db = random_matrix(10, 8, 5);
  try {
    build_index(view(db), "NoSuchIndex42");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("eval.index 'NoSuchIndex42'"));
  }
}

TEST(Retrieval, RangedSearchEqualsNaivePerQueryReference) {
  // More rows than one database block and queries than one query block, so block edges
  // are crossed; ranges of several shapes, including empty and two-piece ones.
  const auto db = random_matrix(5000, 24, 6);
  const auto queries = random_matrix(600, 24, 7);
  Rng rng(8);
  std::vector<RowRanges> allowed(queries.rows);
  for (std::size_t q = 0; q < queries.rows; ++q) {
    const std::size_t centre = q * 8;
    switch (q % 4) {
      case 0:
        allowed[q] = RowRanges::one(centre > 300 ? centre - 300 : 0, centre);
        break;
      case 1:
        allowed[q] = RowRanges::all_but(db.rows, centre, std::min(db.rows, centre + 50));
        break;
      case 2:
        allowed[q] = RowRanges::one(centre, centre);
        break;  // empty
      default: {
        const std::size_t b = rng.uniform_index(db.rows);
        allowed[q] = RowRanges::one(b, std::min(db.rows, b + 1 + rng.uniform_index(3)));
      }
    }
  }
  const std::size_t k = 5;
  const Neighbours got = search_ranges(view(db), view(queries), allowed, k);
  for (std::size_t q = 0; q < queries.rows; ++q) {
    expect_equal(got, q, brute_force(db, queries.row(q), allowed[q], k), k);
  }
}

TEST(Retrieval, RowRanges) {
  const RowRanges but = RowRanges::all_but(10, 3, 5);
  EXPECT_EQ(but.size(), 8u);
  EXPECT_TRUE(but.contains(2));
  EXPECT_FALSE(but.contains(3));
  EXPECT_FALSE(but.contains(4));
  EXPECT_TRUE(but.contains(5));
  EXPECT_FALSE(but.contains(10));
  EXPECT_EQ(RowRanges::one(4, 4).size(), 0u);
}

TEST(Descriptors, NormalizeRejectsZeroAndNaNRows) {
  bank::DescriptorMatrix m(2, 3);
  m.values = {3, 4, 0, 0, 0, 0};
  try {
    bank::l2_normalize(m);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("descriptor 1 is all zeros"));
  }
  EXPECT_FLOAT_EQ(m.values[0], 0.6f);
  m.values = {1, std::numeric_limits<float>::quiet_NaN(), 0, 1, 0, 0};
  EXPECT_THROW(bank::l2_normalize(m), Error);
}

class CountingDescriber : public bank::Describer {
 public:
  std::string name() const override { return "counting"; }
  std::size_t dimension() const override { return 2; }
  void describe(const std::vector<std::size_t>& frames, float* out) override {
    max_batch = std::max(max_batch, frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      out[2 * i] = static_cast<float>(frames[i]);
      out[2 * i + 1] = 1.0f;
    }
  }
  std::size_t max_batch = 0;
};

TEST(Descriptors, ComputeInBatchesFillsEveryRow) {
  CountingDescriber describer;
  const bank::DescriptorMatrix m = bank::compute_descriptors(describer, 10, 4, ProgressMode::kOff);
  EXPECT_EQ(describer.max_batch, 4u);
  ASSERT_EQ(m.rows, 10u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_FLOAT_EQ(m.row(i)[0], float(i));
  EXPECT_THROW(bank::compute_descriptors(describer, 10, 0, ProgressMode::kOff), Error);
}

TEST(Descriptors, SharesDescribeEveryOtherBatchAndSumToTheWhole) {
  // Two "ranks" in one process: each describes its batches; `sum` adds the other's rows.
  bank::DescriptorMatrix parts[2];
  for (std::size_t rank = 0; rank < 2; ++rank) {
    CountingDescriber describer;
    parts[rank] = bank::compute_descriptors(describer, 10, 4, ProgressMode::kOff,
                                            {rank, 2, [](float*, std::size_t) {}});
  }
  // Batches [0, 4) and [8, 10) are rank 0's, [4, 8) rank 1's; the rest stays zero.
  for (std::size_t i = 0; i < 10; ++i) {
    const bool first = i < 4 || i >= 8;
    EXPECT_FLOAT_EQ(parts[0].row(i)[0], first ? float(i) : 0.0f) << i;
    EXPECT_FLOAT_EQ(parts[1].row(i)[0], first ? 0.0f : float(i)) << i;
  }
  CountingDescriber describer;
  std::size_t summed = 0;
  const bank::DescriptorMatrix whole = bank::compute_descriptors(
      describer, 10, 4, ProgressMode::kOff, {1, 2, [&](float* values, std::size_t count) {
                                               summed = count;
                                               for (std::size_t i = 0; i < count; ++i)
                                                 values[i] += parts[0].values[i];
                                             }});
  EXPECT_EQ(summed, 20u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_FLOAT_EQ(whole.row(i)[0], float(i));
}

}  // namespace
}  // namespace lidarpr::eval
