#include "projection/curvature.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "data/sensor_model.h"
#include "projection/beam_table.h"
#include "projection/preprocess.h"
#include "projection_test_util.h"

namespace lidarpr::projection {
namespace {

using ::testing::HasSubstr;

std::vector<data::Point> plane_points(std::uint64_t seed, std::size_t n) {
  // z = 0.3 x - 0.2 y + 1, a tilted plane.
  Rng rng(seed);
  std::vector<data::Point> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = rng.uniform(-5, 5), y = rng.uniform(-5, 5);
    pts.push_back({static_cast<float>(x), static_cast<float>(y),
                   static_cast<float>(0.3 * x - 0.2 * y + 1), 0.5f});
  }
  return pts;
}

TEST(Curvature, PlaneIsFlat) {
  const auto pts = plane_points(1, 2000);
  const auto kappa = curvature_exact(pts, 30);
  for (const float k : kappa) EXPECT_LT(k, 1e-4f);
}

TEST(Curvature, LineIsFlat) {
  std::vector<data::Point> pts;
  for (int i = 0; i < 200; ++i) pts.push_back({0.1f * i, 0.05f * i, -0.02f * i, 0});
  for (const float k : curvature_exact(pts, 20)) EXPECT_LT(k, 1e-5f);
}

TEST(Curvature, CornerMatchesClosedForm) {
  // Points t * e_x, t * e_y, t * e_z for t = 1..n; with K = all points every point sees the
  // same covariance C = (Q/N) I - (S/N)^2 11^T: eigenvalues Q/N - 3 (S/N)^2 and Q/N (twice).
  const int n = 10;
  std::vector<data::Point> pts;
  double S = 0, Q = 0;
  for (int t = 1; t <= n; ++t) {
    pts.push_back({static_cast<float>(t), 0, 0, 0});
    pts.push_back({0, static_cast<float>(t), 0, 0});
    pts.push_back({0, 0, static_cast<float>(t), 0});
    S += t;
    Q += t * t;
  }
  const double N = 3.0 * n;
  const double small = Q / N - 3 * (S / N) * (S / N), big = Q / N;
  const double expected = std::min(small, big) / (small + 2 * big);
  EXPECT_NEAR(covariance_curvature(pts), expected, 1e-9);
  const auto kappa = curvature_exact(pts, static_cast<int>(N));
  for (const float k : kappa) EXPECT_NEAR(k, expected, 1e-6);
}

TEST(Curvature, IsotropicScatterIsOneThird) {
  std::vector<data::Point> pts = {{1, 0, 0, 0},  {-1, 0, 0, 0}, {0, 1, 0, 0},
                                  {0, -1, 0, 0}, {0, 0, 1, 0},  {0, 0, -1, 0}};
  EXPECT_NEAR(covariance_curvature(pts), 1.0 / 3.0, 1e-9);
}

TEST(Curvature, ExactMatchesBruteForceNeighbours) {
  const auto scan = test::random_scan(7, 600, 5.0, 2.0);
  const int k = 12;
  const auto kappa = curvature_exact(scan.points, k);
  for (std::size_t i = 0; i < scan.size(); i += 37) {
    std::vector<std::pair<float, std::size_t>> d;
    const auto& p = scan.points[i];
    for (std::size_t j = 0; j < scan.size(); ++j) {
      const auto& q = scan.points[j];
      d.push_back(
          {(q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y) + (q.z - p.z) * (q.z - p.z), j});
    }
    std::sort(d.begin(), d.end());
    std::vector<data::Point> nn;
    for (int j = 0; j < k; ++j) nn.push_back(scan.points[d[static_cast<std::size_t>(j)].second]);
    EXPECT_NEAR(kappa[i], covariance_curvature(nn), 1e-5) << "point " << i;
  }
}

TEST(Curvature, DegenerateInputs) {
  EXPECT_TRUE(curvature_exact({}, 30).empty());
  const std::vector<data::Point> two = {{0, 0, 0, 0}, {1, 1, 1, 0}};
  EXPECT_EQ(curvature_exact(two, 30), std::vector<float>(2, 0.0f));
  std::vector<float> same(5, 0.2f);
  min_max_normalise(same);
  EXPECT_EQ(same, std::vector<float>(5, 0.0f));
  std::vector<float> v = {1, 3, 2};
  min_max_normalise(v);
  EXPECT_EQ(v, (std::vector<float>{0, 1, 0.5f}));
}

TEST(Curvature, RejectsBadParameters) {
  try {
    curvature_exact(plane_points(1, 10), 2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("preprocess.curvature.k must be >= 3, got 2"));
  }
  CurvatureConfig config;
  config.fast_col_radius = 600;
  const auto pts = plane_points(1, 10);
  try {
    curvature_fast(pts, std::vector<std::uint16_t>(10, 0), 1, config, 1000);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("fast_col_radius 600 spans more than the 1000 azimuth bins"));
  }
  try {
    curvature_fast(pts, std::vector<std::uint16_t>(3, 0), 1, config, 1000);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("10 points but 3 beam rows"));
  }
}

TEST(Curvature, FastPathIsFlatOnASyntheticWall) {
  // A wall at x = 10 scanned by a 16-beam sensor: the fast grid's neighbours are its
  // neighbouring beams and firings, all on the plane.
  const auto sensor = data::sensor_model_preset("vlp16");
  const BeamTable table(sensor);
  data::Scan scan;
  const auto laser_of_row = sensor.rows_top_down();
  for (int row = 0; row < table.rows(); ++row) {
    const double el = table.elevation_deg(row) * M_PI / 180.0;
    for (int a = -200; a <= 200; ++a) {
      const double az = a * 2 * M_PI / sensor.azimuth_samples;
      const double r = 10.0 / (std::cos(el) * std::cos(az));
      scan.points.push_back({static_cast<float>(10.0),
                             static_cast<float>(r * std::cos(el) * std::sin(az)),
                             static_cast<float>(r * std::sin(el)), 0.5f});
      scan.ring.push_back(static_cast<std::uint16_t>(laser_of_row[static_cast<std::size_t>(row)]));
    }
  }
  const auto rows = beam_rows(scan, sensor);
  CurvatureConfig config;
  config.k = 20;
  const auto kappa =
      curvature_fast(scan.points, rows, table.rows(), config, sensor.azimuth_samples);
  for (const float k : kappa) EXPECT_LT(k, 1e-4f);
}

// The fast path against a brute-force reference of its own definition: with k above the
// window size no K-nearest selection happens, so each point's kappa is that of every grid
// owner (nearest return of its cell) in its window within the gate, plus the point itself.
// Points on a ring around the sensor so that windows wrap around azimuth +-pi; several
// points per cell and empty cells.
TEST(Curvature, FastPathMatchesBruteForceWindow) {
  const int rows = 6, bins = 64;
  CurvatureConfig config;
  config.k = 1000;
  config.fast_row_radius = 1;
  config.fast_col_radius = 3;
  config.fast_max_distance = 0.8;
  Rng rng(11);
  std::vector<data::Point> pts;
  std::vector<std::uint16_t> row_of;
  for (int i = 0; i < 900; ++i) {
    const double a = rng.uniform(-M_PI, M_PI), r = rng.uniform(3.0, 3.6);
    pts.push_back({static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                   static_cast<float>(rng.uniform(-0.4, 0.4)), 0.5f});
    row_of.push_back(static_cast<std::uint16_t>(rng.uniform_index(rows)));
  }
  const auto kappa = curvature_fast(pts, row_of, rows, config, bins);

  const auto col_of = [&](const data::Point& p) {
    const double a = std::atan2(static_cast<double>(p.y), static_cast<double>(p.x));
    return std::clamp(static_cast<int>(std::floor((a + M_PI) * bins / (2 * M_PI))), 0, bins - 1);
  };
  std::vector<int> owner(static_cast<std::size_t>(rows * bins), -1);
  const auto r2 = [](const data::Point& p) { return p.x * p.x + p.y * p.y + p.z * p.z; };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    auto& o = owner[static_cast<std::size_t>(row_of[i] * bins + col_of(pts[i]))];
    if (o < 0 || r2(pts[i]) < r2(pts[static_cast<std::size_t>(o)])) o = static_cast<int>(i);
  }
  const float gate2 = static_cast<float>(config.fast_max_distance * config.fast_max_distance);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    std::vector<data::Point> nn = {p};
    for (int r = std::max(0, row_of[i] - 1); r <= std::min(rows - 1, row_of[i] + 1); ++r) {
      for (int dc = -3; dc <= 3; ++dc) {
        const int o = owner[static_cast<std::size_t>(r * bins + (col_of(p) + dc + bins) % bins)];
        if (o < 0 || o == static_cast<int>(i)) continue;
        const auto& q = pts[static_cast<std::size_t>(o)];
        const float d2 =
            (q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y) + (q.z - p.z) * (q.z - p.z);
        if (d2 <= gate2) nn.push_back(q);
      }
    }
    EXPECT_NEAR(kappa[i], covariance_curvature(nn), 1e-6)
        << "point " << i << ", " << nn.size() << " neighbours";
  }
}

// The exact path on a real KITTI scan against the brute-force neighbourhood and libm's
// closed form (covariance_curvature), every 211th point.
TEST(Curvature, ExactMatchesBruteForceOnARealKittiScan) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto files = test::kitti_scans(shared, 1);
  if (files.empty()) LIDARPR_SKIP() << "KITTI sample not present";
  const auto sensor = data::sensor_model_preset("hdl64e");
  const auto scan = select_points(data::read_kitti_scan(files[0]), PreprocessConfig{}, sensor);
  const int k = 30;
  const auto kappa = curvature_exact(scan.points, k);
  ASSERT_EQ(kappa.size(), scan.size());
  double largest_error = 0;
  for (std::size_t i = 0; i < scan.size(); i += 211) {
    const auto& p = scan.points[i];
    std::vector<std::pair<float, std::size_t>> d;
    for (std::size_t j = 0; j < scan.size(); ++j) {
      const auto& q = scan.points[j];
      const float dx = q.x - p.x, dy = q.y - p.y, dz = q.z - p.z;
      d.push_back({dx * dx + dy * dy + dz * dz, j});
    }
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    std::vector<data::Point> nn;
    for (int j = 0; j < k; ++j) nn.push_back(scan.points[d[static_cast<std::size_t>(j)].second]);
    const double expected = covariance_curvature(nn);
    largest_error = std::max(largest_error, std::abs(kappa[i] - expected));
    EXPECT_NEAR(kappa[i], expected, 1e-5) << "point " << i;
  }
  std::printf("[ exact ] %zu points, largest |kappa - reference| %.2e\n", scan.size(),
              largest_error);
}

// Fast path against the exact path on the real KITTI sample: the agreement figures in
// docs/benchmarks.md (section projection) come from this test's output.
TEST(Curvature, FastPathAgreesWithExactOnKitti) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto files = test::kitti_scans(shared, 6);
  if (files.empty()) LIDARPR_SKIP() << "KITTI sample not present";
  const auto sensor = data::sensor_model_preset("hdl64e");
  PreprocessConfig config;
  double rho_sum = 0, mad_sum = 0;
  for (const auto& file : files) {
    auto scan = select_points(data::read_kitti_scan(file), config, sensor);
    auto exact = curvature_exact(scan.points, 30);
    auto fast = curvature_fast(scan.points, scan.beam_row, scan.beam_rows, config.curvature,
                               sensor.azimuth_samples);
    min_max_normalise(exact);
    min_max_normalise(fast);
    const double rho = test::spearman(exact, fast), mad = test::mean_abs_diff(exact, fast);
    std::printf("[ agreement ] %s: %zu points, Spearman %.3f, mean |diff| %.4f\n",
                file.filename().c_str(), scan.size(), rho, mad);
    EXPECT_GT(rho, 0.7) << file;
    EXPECT_LT(mad, 0.1) << file;
    rho_sum += rho;
    mad_sum += mad;
  }
  std::printf("[ agreement ] mean over %zu scans: Spearman %.3f, mean |diff| %.4f\n", files.size(),
              rho_sum / static_cast<double>(files.size()),
              mad_sum / static_cast<double>(files.size()));
}

}  // namespace
}  // namespace lidarpr::projection
