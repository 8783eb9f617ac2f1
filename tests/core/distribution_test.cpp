#include "core/distribution.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using lidarpr::testing::TempDir;

TEST(Distribution, MeanAndPopulationStd) {
  const auto m = mean_std({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_DOUBLE_EQ(m.std, 2.0);  // the textbook example: population variance 4
  EXPECT_DOUBLE_EQ(mean_std({}).mean, 0.0);
}

TEST(Distribution, KsStatisticByHand) {
  // F_a - F_b at 1, 2, 3, 4, 5, 7: 0.2, 0.1, 0.3, 0.05, -0.2, 0 -> D = 0.3.
  EXPECT_NEAR(ks_statistic({1, 2, 2, 3, 7}, {2, 2, 4, 5}), 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(ks_statistic({1, 2, 3}, {1, 2, 3}), 0.0);
  EXPECT_DOUBLE_EQ(ks_statistic({1, 2}, {5, 6, 7}), 1.0);
  // Ties across the samples step together: equal multisets in other orders give 0.
  EXPECT_DOUBLE_EQ(ks_statistic({3, 1, 1, 2}, {1, 2, 1, 3}), 0.0);
  EXPECT_THROW(ks_statistic({}, {1}), Error);
}

TEST(Distribution, KsStatisticMatchesScipy) {
  if (!lidarpr::testing::python_has("scipy.stats")) LIDARPR_SKIP() << "no scipy";
  Rng rng(7);
  std::vector<float> a, b;
  for (int i = 0; i < 700; ++i) a.push_back(static_cast<float>(rng.normal(0.0, 1.0)));
  // b: shifted, wider, with ties (rounded to 0.1) so the tie handling is exercised too.
  for (int i = 0; i < 450; ++i) {
    b.push_back(static_cast<float>(std::round(rng.normal(0.3, 1.4) * 10.0) / 10.0));
  }
  TempDir dir;
  auto write = [&](const std::string& name, const std::vector<float>& values) {
    std::ofstream out(dir / name);
    out.precision(9);
    for (const float v : values) out << v << "\n";
  };
  write("a.txt", a);
  write("b.txt", b);
  const auto result =
      lidarpr::testing::run_command(lidarpr::testing::python_binary() +
                                    " -c \"import sys, numpy, scipy.stats as s; a = "
                                    "numpy.loadtxt(sys.argv[1], dtype=numpy.float32);"
                                    " b = numpy.loadtxt(sys.argv[2], dtype=numpy.float32); "
                                    "print(repr(s.ks_2samp(a, b).statistic))\" " +
                                    (dir / "a.txt").string() + " " + (dir / "b.txt").string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NEAR(ks_statistic(a, b), std::stod(result.output), 1e-12);
}

TEST(Distribution, EvenlySpacedSampleKeepsOrderAndEnds) {
  const std::vector<float> values{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_EQ(evenly_spaced_sample(values, 20), values);
  EXPECT_EQ(evenly_spaced_sample(values, 5), (std::vector<float>{0, 2, 4, 6, 8}));
  EXPECT_EQ(evenly_spaced_sample(values, 3), (std::vector<float>{0, 3, 6}));
}

}  // namespace
}  // namespace lidarpr
