#pragma once
// Helpers shared by the projection tests: synthetic scans and the real KITTI sample.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "data/scan.h"
#include "data/scan_readers.h"
#include "support/test_support.h"

namespace lidarpr::projection::test {

/// Points uniform in a box, intensity uniform in [0, 1].
inline data::Scan random_scan(std::uint64_t seed, std::size_t n, double half_xy = 30.0,
                              double half_z = 1.4) {
  Rng rng(seed);
  data::Scan scan;
  for (std::size_t i = 0; i < n; ++i) {
    scan.points.push_back({static_cast<float>(rng.uniform(-half_xy, half_xy)),
                           static_cast<float>(rng.uniform(-half_xy, half_xy)),
                           static_cast<float>(rng.uniform(-half_z, half_z)),
                           static_cast<float>(rng.uniform())});
  }
  return scan;
}

/// The KITTI 00 sample scans present in ../shared (sorted by frame id), at most `limit`.
inline std::vector<std::filesystem::path> kitti_scans(const std::filesystem::path& shared,
                                                      std::size_t limit = 100) {
  std::vector<std::filesystem::path> files;
  const auto dir = shared / "data/kitti/sequences/00/velodyne";
  if (!std::filesystem::exists(dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".bin") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.size() > limit) files.resize(limit);
  return files;
}

/// Ranks with ties averaged.
inline std::vector<double> ranks(const std::vector<float>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + j);
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = rank;
    i = j + 1;
  }
  return r;
}

inline double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

inline double spearman(const std::vector<float>& a, const std::vector<float>& b) {
  return pearson(ranks(a), ranks(b));
}

inline double mean_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(static_cast<double>(a[i]) - b[i]);
  return a.empty() ? 0.0 : s / static_cast<double>(a.size());
}

}  // namespace lidarpr::projection::test
