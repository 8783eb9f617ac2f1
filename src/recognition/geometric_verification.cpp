#include "recognition/geometric_verification.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "core/error.h"
#include "core/voxel_key.h"
#include "recognition/gicp.h"
#include "recognition/pcl_registration.h"

namespace lidarpr::recognition {
namespace {

/// Overlap and fitness of `query` moved by `T` onto `candidate` (config.inlier_distance_m).
void score(const VerificationCloud& query, const GicpTarget& candidate, const Eigen::Isometry3d& T,
           const VerificationConfig& config, VerificationResult& result) {
  const auto limit = static_cast<float>(config.inlier_distance_m * config.inlier_distance_m);
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  std::size_t inliers = 0;
  double sum = 0;
  for (std::size_t i = 0; i < query.size(); ++i) {
    const Eigen::Vector3f p = R * Eigen::Vector3f(&query.xyz[3 * i]) + t;
    float squared = 0;
    // The bound is inclusive, as the inlier test (<= limit): nudge it past float rounding.
    if (candidate.nearest(p.data(), std::nextafter(limit, 2 * limit), &squared) >= 0 &&
        squared <= limit) {
      ++inliers;
      sum += squared;
    }
  }
  const auto n = static_cast<double>(query.size());
  result.overlap = query.size() == 0 ? 0.0 : static_cast<double>(inliers) / n;
  result.fitness =
      inliers > 0 ? sum / static_cast<double>(inliers) : std::numeric_limits<double>::infinity();
}

/// The centroids of the points of each occupied voxel of side `voxel_size_m`, x, y, z per
/// point; point(i) gives point i of `count` (already finite) as three floats.
template <typename PointAt>
std::vector<float> voxel_centroids(std::size_t count, const PointAt& point, double voxel_size_m) {
  // (voxel key, point) sorted by key: each run of one key is a voxel.
  const double inverse = 1.0 / voxel_size_m;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const auto [x, y, z] = point(i);
    if (const auto key = voxel_key(x, y, z, inverse)) {
      keyed.emplace_back(*key, static_cast<std::uint32_t>(i));
    }
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<float> xyz;
  for (std::size_t begin = 0; begin < keyed.size();) {
    std::size_t end = begin;
    double sx = 0, sy = 0, sz = 0;
    for (; end < keyed.size() && keyed[end].first == keyed[begin].first; ++end) {
      const auto [x, y, z] = point(keyed[end].second);
      sx += x;
      sy += y;
      sz += z;
    }
    const auto n = static_cast<double>(end - begin);
    xyz.insert(xyz.end(), {static_cast<float>(sx / n), static_cast<float>(sy / n),
                           static_cast<float>(sz / n)});
    begin = end;
  }
  return xyz;
}

/// Nearest points a coarse level's planes are fitted to: a voxel cloud of 2 m has a
/// tenth of the 0.5 m cloud's points, and 20 of them would span whole buildings.
constexpr int kCoarseNormalNeighbours = 8;

/// The coarse-to-fine levels of config.coarse_voxels_m: `initial` refined by a registration
/// of the two clouds voxelled again at each size, coarsest first.
Eigen::Isometry3d coarse_alignment(const VerificationCloud& source, const VerificationCloud& target,
                                   Eigen::Isometry3d initial, const VerificationConfig& config,
                                   int& iterations) {
  for (const double voxel : config.coarse_voxels_m) {
    const auto coarser = [voxel](const VerificationCloud& cloud) {
      VerificationCloud out;
      out.xyz = voxel_centroids(
          cloud.size(),
          [&](std::size_t i) {
            return std::array<float, 3>{cloud.xyz[3 * i], cloud.xyz[3 * i + 1],
                                        cloud.xyz[3 * i + 2]};
          },
          voxel);
      out.normals = plane_normals(out.xyz, kCoarseNormalNeighbours);
      return out;
    };
    const VerificationCloud coarse_source = coarser(source);
    const VerificationCloud coarse_target = coarser(target);
    if (coarse_source.size() < kCoarseNormalNeighbours ||
        coarse_target.size() < kCoarseNormalNeighbours) {
      continue;  // too few points at this size to register by
    }
    const GicpTarget tree(coarse_target.xyz, coarse_target.normals);
    GicpSettings settings;
    settings.max_correspondence_m = std::max(config.max_correspondence_m, 3.0 * voxel);
    settings.max_iterations = config.max_iterations;
    const GicpResult aligned =
        tree.align(coarse_source.xyz, coarse_source.normals, initial, settings);
    iterations += aligned.iterations;
    initial = aligned.T_target_source;
  }
  return initial;
}

}  // namespace

VerificationCloud verification_cloud(const data::Scan& scan, double voxel_size_m) {
  VerificationCloud out;
  const auto finite = [](const data::Point& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  };
  if (!(voxel_size_m > 0)) {
    out.xyz.reserve(3 * scan.size());
    for (const auto& p : scan.points) {
      if (!finite(p)) continue;
      out.xyz.insert(out.xyz.end(), {p.x, p.y, p.z});
    }
    return out;
  }
  std::vector<std::uint32_t> kept;
  kept.reserve(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (finite(scan.points[i])) kept.push_back(static_cast<std::uint32_t>(i));
  }
  out.xyz = voxel_centroids(
      kept.size(),
      [&](std::size_t i) {
        const auto& p = scan.points[kept[i]];
        return std::array<float, 3>{p.x, p.y, p.z};
      },
      voxel_size_m);
  return out;
}

void prepare_for_registration(VerificationCloud& cloud, const VerificationConfig& config) {
  if (config.method == VerificationMethod::kFastGicp && cloud.normals.size() != cloud.xyz.size()) {
    cloud.normals = plane_normals(cloud.xyz, config.normal_neighbours);
  }
}

VerificationResult verify(const VerificationCloud& query, const VerificationCloud& candidate,
                          const Eigen::Isometry3d& initial_T_candidate_query,
                          const VerificationConfig& config) {
  if (config.method == VerificationMethod::kNone) {
    fail("geometric verification was asked for with loop.policy.verification.method none");
  }
  if (query.size() == 0 || candidate.size() == 0) {
    fail("geometric verification needs two clouds with points (got {} and {})", query.size(),
         candidate.size());
  }
  VerificationResult result;
  if (config.method == VerificationMethod::kFastGicp) {
    // Normals the map did not keep are computed here, for this call only.
    VerificationCloud query_prepared, candidate_prepared;
    const auto prepared = [&](const VerificationCloud& cloud,
                              VerificationCloud& copy) -> const VerificationCloud& {
      if (cloud.normals.size() == cloud.xyz.size()) return cloud;
      copy = cloud;
      prepare_for_registration(copy, config);
      return copy;
    };
    const VerificationCloud& source = prepared(query, query_prepared);
    const VerificationCloud& target = prepared(candidate, candidate_prepared);
    int coarse_iterations = 0;
    const Eigen::Isometry3d start =
        coarse_alignment(source, target, initial_T_candidate_query, config, coarse_iterations);
    const GicpTarget tree(target.xyz, target.normals);
    GicpSettings settings;
    settings.max_correspondence_m = config.max_correspondence_m;
    settings.max_iterations = config.max_iterations;
    const GicpResult aligned = tree.align(source.xyz, source.normals, start, settings);
    result.converged = aligned.converged;
    result.iterations = coarse_iterations + aligned.iterations;
    result.T_candidate_query = aligned.T_target_source;
    score(source, tree, result.T_candidate_query, config, result);
  } else {
    const PclRegistration aligned =
        register_with_pcl(query, candidate, initial_T_candidate_query, config);
    result.converged = aligned.converged;
    result.T_candidate_query = aligned.T_candidate_query;
    const std::vector<float> no_normals;
    const GicpTarget tree(candidate.xyz, no_normals);
    score(query, tree, result.T_candidate_query, config, result);
  }
  result.accepted = result.converged && result.overlap >= config.min_overlap &&
                    result.fitness <= config.max_fitness;
  return result;
}

}  // namespace lidarpr::recognition
