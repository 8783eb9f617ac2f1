#include "projection/nearest_neighbours.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "data/sensor_model.h"
#include "projection/preprocess.h"
#include "projection_test_util.h"

namespace lidarpr::projection {
namespace {

using ::testing::HasSubstr;

/// Squared distance as nanoflann's L2_Simple_Adaptor computes it, in float.
float squared_distance(const data::Point& a, const data::Point& b) {
  const float dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  return dx * dx + dy * dy + dz * dz;
}

/// One point's neighbourhood as visited: indices and the squared distances to them.
struct Visited {
  std::vector<std::uint32_t> index;
  std::vector<float> d2;
  int visits = 0;
};

std::vector<Visited> visit_all(const std::vector<data::Point>& points, std::size_t k) {
  std::vector<Visited> out(points.size());
  for_each_k_nearest(points, k, [&](std::size_t i, const Neighbourhood& n) {
    auto& v = out.at(i);
    ++v.visits;
    for (std::size_t j = 0; j < n.count; ++j) {
      const auto& q = points.at(n.index[j]);
      // The coordinates handed over are the cloud's own.
      EXPECT_EQ(n.x[j], q.x);
      EXPECT_EQ(n.y[j], q.y);
      EXPECT_EQ(n.z[j], q.z);
      v.index.push_back(n.index[j]);
      v.d2.push_back(squared_distance(points[i], q));
    }
    std::sort(v.d2.begin(), v.d2.end());
  });
  return out;
}

/// The brute-force reference: every distance, sorted, the k smallest.
std::vector<float> brute_force_distances(const std::vector<data::Point>& points, std::size_t i,
                                         std::size_t k) {
  std::vector<float> d2;
  for (const auto& q : points) d2.push_back(squared_distance(points[i], q));
  std::sort(d2.begin(), d2.end());
  d2.resize(std::min(k, d2.size()));
  return d2;
}

/// Every point visited once, with the k smallest distances of the brute force (bit for bit:
/// the same float formula), no neighbour twice, and, when `distinct` (no two distances
/// equal at the k-th place), the same neighbours.
void expect_exact(const std::vector<data::Point>& points, std::size_t k, std::size_t stride = 1) {
  const auto visited = visit_all(points, k);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& v = visited[i];
    ASSERT_EQ(v.visits, 1) << "point " << i;
    if (i % stride != 0) continue;
    const auto reference = brute_force_distances(points, i, k);
    ASSERT_EQ(v.d2, reference) << "point " << i << " of " << points.size() << ", k " << k;
    auto unique = v.index;
    std::sort(unique.begin(), unique.end());
    EXPECT_EQ(std::adjacent_find(unique.begin(), unique.end()), unique.end()) << "point " << i;
  }
}

std::vector<data::Point> uniform_cloud(std::uint64_t seed, std::size_t n, float half) {
  Rng rng(seed);
  std::vector<data::Point> points;
  for (std::size_t i = 0; i < n; ++i) {
    points.push_back({static_cast<float>(rng.uniform(-half, half)),
                      static_cast<float>(rng.uniform(-half, half)),
                      static_cast<float>(rng.uniform(-half, half)), 0});
  }
  return points;
}

TEST(KNearest, MatchesBruteForceOnAUniformCloud) {
  const auto points = uniform_cloud(3, 3000, 5.0f);
  expect_exact(points, 30);
  expect_exact(points, 1);
  expect_exact(points, 7);
  expect_exact(points, 100, 3);  // more neighbours than a leaf holds
}

TEST(KNearest, SameNeighboursAsBruteForceWhenNoDistancesTie) {
  const auto points = uniform_cloud(4, 1500, 2.0f);
  const std::size_t k = 12;
  const auto visited = visit_all(points, k);
  for (std::size_t i = 0; i < points.size(); i += 7) {
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::size_t j = 0; j < points.size(); ++j) {
      all.emplace_back(squared_distance(points[i], points[j]), static_cast<std::uint32_t>(j));
    }
    std::sort(all.begin(), all.end());
    ASSERT_LT(all[k - 1].first, all[k].first) << "a tie at the k-th place: pick another seed";
    std::vector<std::uint32_t> expected;
    for (std::size_t j = 0; j < k; ++j) expected.push_back(all[j].second);
    std::sort(expected.begin(), expected.end());
    auto got = visited[i].index;
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected) << "point " << i;
    EXPECT_NE(std::find(got.begin(), got.end(), i), got.end()) << "point " << i << " not its own";
  }
}

// Hard cases for the bounds: a regular grid (many equal distances), duplicates (zero
// distances, more copies than k), a line, clusters far apart with a few isolated points
// (a neighbourhood reaching across empty space), and coordinates far from the origin.
TEST(KNearest, MatchesBruteForceOnHardClouds) {
  std::vector<data::Point> grid;
  for (int x = 0; x < 14; ++x) {
    for (int y = 0; y < 14; ++y) {
      for (int z = 0; z < 3; ++z) grid.push_back({0.5f * x, 0.5f * y, 0.5f * z, 0});
    }
  }
  expect_exact(grid, 30);

  std::vector<data::Point> duplicates = uniform_cloud(5, 200, 1.0f);
  for (int copy = 0; copy < 40; ++copy) duplicates.push_back({0.25f, -0.5f, 0.125f, 0});
  expect_exact(duplicates, 30);

  std::vector<data::Point> line;
  for (int i = 0; i < 500; ++i) line.push_back({0.1f * i, 0.05f * i, -0.02f * i, 0});
  expect_exact(line, 20);

  Rng rng(6);
  std::vector<data::Point> clusters;
  for (int c = 0; c < 5; ++c) {
    for (int i = 0; i < 120; ++i) {
      clusters.push_back({static_cast<float>(100 * c + rng.uniform(-0.5, 0.5)),
                          static_cast<float>(rng.uniform(-0.5, 0.5)),
                          static_cast<float>(rng.uniform(-0.1, 0.1)), 0});
    }
  }
  for (int i = 0; i < 6; ++i) clusters.push_back({50.0f * i + 25, 40.0f, -3.0f * i, 0});
  expect_exact(clusters, 30);

  auto far = uniform_cloud(7, 1000, 3.0f);
  for (auto& p : far) {
    p.x += 4000.0f;
    p.y -= 2500.0f;
  }
  expect_exact(far, 30);
}

TEST(KNearest, TinyClouds) {
  for (const std::size_t n : {1, 2, 3, 29, 30, 31, 59, 60, 61, 64, 65, 200}) {
    const auto points = uniform_cloud(8 + n, n, 1.0f);
    expect_exact(points, 30);
    const auto visited = visit_all(points, 30);
    for (const auto& v : visited) EXPECT_EQ(v.index.size(), std::min<std::size_t>(30, n));
  }
  int visits = 0;
  for_each_k_nearest({}, 30, [&](std::size_t, const Neighbourhood&) { ++visits; });
  EXPECT_EQ(visits, 0);
}

// A real KITTI 00 scan as the exact curvature sees it (after ROI and ground removal):
// every 97th point against the brute force over all of them.
TEST(KNearest, MatchesBruteForceOnARealKittiScan) {
  LIDARPR_REQUIRE_SHARED(shared);
  const auto files = test::kitti_scans(shared, 1);
  if (files.empty()) LIDARPR_SKIP() << "KITTI sample not present";
  const auto sensor = data::sensor_model_preset("hdl64e");
  const auto scan = select_points(data::read_kitti_scan(files[0]), PreprocessConfig{}, sensor);
  ASSERT_GT(scan.size(), 50000u);
  expect_exact(scan.points, 30, 97);
}

TEST(KNearest, RejectsBadInput) {
  const auto points = uniform_cloud(9, 10, 1.0f);
  const auto nothing = [](std::size_t, const Neighbourhood&) {};
  try {
    for_each_k_nearest(points, 0, nothing);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("k must be >= 1, got 0"));
  }
  auto bad = points;
  bad[4].y = std::numeric_limits<float>::quiet_NaN();
  try {
    for_each_k_nearest(bad, 3, nothing);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("point 4 is not finite"));
  }
  bad[4].y = std::numeric_limits<float>::infinity();
  EXPECT_THROW(for_each_k_nearest(bad, 3, nothing), Error);
}

}  // namespace
}  // namespace lidarpr::projection
