#pragma once
/// \file
/// lidarpr's generalized ICP (Segal, Haehnel and Thrun, "Generalized-ICP", RSS 2009) on Eigen
/// and nanoflann (the normals' neighbourhoods from projection/nearest_neighbours.h): the
/// plane-to-plane model, in which each point's covariance is that of a plane through it, C = R
/// diag(eps, 1, 1) R^T with the plane's normal as R's first column (eq. 8 of the paper; eps = 0.001
/// as in PCL's GeneralizedIterativeClosestPoint), solved by Gauss-Newton on SE(3) with
/// correspondences re-found (nearest neighbour within a distance) at every iteration. The normals
/// are a property of a cloud alone, so a map computes them once per place (plane_normals) instead
/// of once per registration, which is where PCL's implementation spends most of its time; see
/// docs/benchmarks.md, section loop.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

namespace lidarpr::recognition {

/// Unit normal of the plane through each point's `neighbours` nearest points (itself
/// included): the eigenvector of their covariance with the smallest eigenvalue, x, y, z of
/// point i at [3 i .. 3 i + 2]. A point with fewer than 3 neighbours gets the normal (0, 0, 1)
/// (its covariance is then that of a horizontal plane, as good a guess as any). `xyz` holds
/// x, y, z per point. Throws lidarpr::Error for neighbours < 3.
std::vector<float> plane_normals(const std::vector<float>& xyz, int neighbours);

struct GicpSettings {
  double max_correspondence_m = 2.0;  ///< Pairs farther apart after the move are ignored
  int max_iterations = 50;
  /// Converged when an update turns by less than this [rad] and moves by less than
  /// translation_epsilon_m.
  double rotation_epsilon_rad = 1e-5;
  double translation_epsilon_m = 1e-4;
  double plane_epsilon = 1e-3;  ///< The covariance's variance along the normal (eps above)
};

struct GicpResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  int iterations = 0;
  std::size_t correspondences = 0;  ///< Pairs of the last iteration
};

/// A target cloud with its search structure, built once and registered against many times.
class GicpTarget {
 public:
  /// `xyz` and `normals` as plane_normals gives them (the arrays are referenced, not copied:
  /// they must outlive the target); `normals` may be empty for a target that is only
  /// searched (nearest), not aligned onto. Throws lidarpr::Error when the sizes disagree.
  GicpTarget(const std::vector<float>& xyz, const std::vector<float>& normals);
  ~GicpTarget();
  GicpTarget(const GicpTarget&) = delete;
  GicpTarget& operator=(const GicpTarget&) = delete;

  std::size_t size() const;
  /// The nearest target point to (x, y, z) closer than sqrt(max_squared_m2): its index and
  /// squared distance, or -1 and +inf.
  std::int64_t nearest(const float* point, float max_squared_m2, float* squared_m2) const;

  /// Registers `source` (xyz and normals as above) onto the target from `initial`. Throws
  /// lidarpr::Error when the target or the source has no normals.
  GicpResult align(const std::vector<float>& source_xyz, const std::vector<float>& source_normals,
                   const Eigen::Isometry3d& initial, const GicpSettings& settings) const;

 private:
  struct Tree;
  const std::vector<float>& xyz_;
  const std::vector<float>& normals_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace lidarpr::recognition
