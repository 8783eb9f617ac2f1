#include "recognition/gicp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "core/error.h"
#include "data/scan.h"
#include "projection/nearest_neighbours.h"

namespace lidarpr::recognition {
namespace {

/// nanoflann's view of an interleaved x, y, z array.
struct XyzAdaptor {
  const std::vector<float>& xyz;
  std::size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return xyz[3 * i + dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;
  }
};

using XyzTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, XyzAdaptor>,
                                                    XyzAdaptor, 3, std::uint32_t>;

/// Leaf size of the trees: nanoflann's default (10) measured within 3 % of 8 and 16 on
/// 0.5 m-voxel HDL-64E clouds (bench verification_bench).
constexpr std::size_t kLeafSize = 10;

/// nanoflann result set for the single nearest point within a bound: the bound prunes the
/// tree from the start, which a k = 1 KNNResultSet (bound = +inf) cannot.
class NearestWithin {
 public:
  explicit NearestWithin(float max_squared) : worst_(max_squared) {}
  std::size_t size() const { return index_ < 0 ? 0 : 1; }
  bool full() const { return true; }
  bool addPoint(float squared, std::uint32_t index) {
    if (squared < worst_) {
      worst_ = squared;
      index_ = index;
    }
    return true;
  }
  float worstDist() const { return worst_; }
  std::int64_t index() const { return index_; }

 private:
  float worst_;
  std::int64_t index_ = -1;
};

Eigen::Vector3d vector_at(const std::vector<float>& xyz, std::size_t i) {
  return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

std::vector<float> plane_normals(const std::vector<float>& xyz, int neighbours) {
  if (neighbours < 3) {
    fail("loop.policy.verification.normal_neighbours must be >= 3, got {}", neighbours);
  }
  const std::size_t n = xyz.size() / 3;
  std::vector<float> normals(xyz.size(), 0.0f);
  for (std::size_t i = 0; i < n; ++i) normals[3 * i + 2] = 1.0f;
  if (n < 3) return normals;
  std::vector<data::Point> points(n);
  for (std::size_t i = 0; i < n; ++i) points[i] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], 0};
  // Every point's neighbourhood at once (projection/nearest_neighbours.h), as the exact
  // curvature takes its own: a leaf at a time rather than a tree search per point.
  projection::for_each_k_nearest(
      points, static_cast<std::size_t>(neighbours),
      [&](std::size_t i, const projection::Neighbourhood& found) {
        if (found.count < 3) return;
        // Covariance about the neighbourhood's mean, in double around the query point (the
        // offsets are metres, their squares well inside float's range, but sums of 20 are
        // not).
        const Eigen::Vector3d origin = vector_at(xyz, i);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < found.count; ++j) {
          const Eigen::Vector3d d = Eigen::Vector3d(found.x[j], found.y[j], found.z[j]) - origin;
          sum += d;
          outer.noalias() += d * d.transpose();
        }
        const double count = static_cast<double>(found.count);
        const Eigen::Matrix3d covariance =
            outer / count - (sum / count) * (sum / count).transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
        solver.computeDirect(covariance);
        const Eigen::Vector3d normal = solver.eigenvectors().col(0).normalized();
        if (!normal.allFinite()) return;
        for (int d = 0; d < 3; ++d) {
          normals[3 * i + static_cast<std::size_t>(d)] = static_cast<float>(normal[d]);
        }
      });
  return normals;
}

struct GicpTarget::Tree {
  XyzAdaptor adaptor;
  XyzTree index;
  explicit Tree(const std::vector<float>& xyz)
      : adaptor{xyz}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}
};

GicpTarget::GicpTarget(const std::vector<float>& xyz, const std::vector<float>& normals)
    : xyz_(xyz), normals_(normals) {
  if (xyz.size() % 3 != 0 || (!normals.empty() && normals.size() != xyz.size())) {
    fail(
        "GICP target: {} coordinates and {} normal components (expected 3 per point, as many "
        "of each)",
        xyz.size(), normals.size());
  }
  tree_ = std::make_unique<Tree>(xyz_);
}

GicpTarget::~GicpTarget() = default;

std::size_t GicpTarget::size() const {
  return xyz_.size() / 3;
}

std::int64_t GicpTarget::nearest(const float* point, float max_squared_m2,
                                 float* squared_m2) const {
  NearestWithin result(max_squared_m2);
  tree_->index.findNeighbors(result, point, nanoflann::SearchParams(10, 0.0f, false));
  if (squared_m2 != nullptr) {
    *squared_m2 = result.index() < 0 ? std::numeric_limits<float>::infinity() : result.worstDist();
  }
  return result.index();
}

GicpResult GicpTarget::align(const std::vector<float>& source_xyz,
                             const std::vector<float>& source_normals,
                             const Eigen::Isometry3d& initial, const GicpSettings& settings) const {
  if (normals_.size() != xyz_.size()) fail("GICP: a target without normals cannot be aligned onto");
  if (source_xyz.size() % 3 != 0 || source_normals.size() != source_xyz.size()) {
    fail(
        "GICP source: {} coordinates and {} normal components (expected 3 per point, as many "
        "of each)",
        source_xyz.size(), source_normals.size());
  }
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  const std::size_t n = source_xyz.size() / 3;
  const auto max_squared =
      static_cast<float>(settings.max_correspondence_m * settings.max_correspondence_m);
  const double flatten = 1.0 - settings.plane_epsilon;
  GicpResult result;
  result.T_target_source = initial;
  for (int iteration = 0; iteration < settings.max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    const Eigen::Matrix3d R = result.T_target_source.linear();
    const Eigen::Vector3d t = result.T_target_source.translation();
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = R * vector_at(source_xyz, i) + t;
      const float moved[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()),
                              static_cast<float>(p.z())};
      const std::int64_t j = nearest(moved, max_squared, nullptr);
      if (j < 0) continue;
      const auto jj = static_cast<std::size_t>(j);
      // C_target + R C_source R^T, with C = I - (1 - eps) n n^T for a plane of normal n.
      const Eigen::Vector3d a = vector_at(normals_, jj);
      const Eigen::Vector3d b = R * vector_at(source_normals, i);
      const Eigen::Matrix3d combined =
          2.0 * Eigen::Matrix3d::Identity() - flatten * (a * a.transpose() + b * b.transpose());
      const Eigen::Matrix3d information = combined.inverse();
      const Eigen::Vector3d residual = vector_at(xyz_, jj) - p;
      // d residual / d (rotation, translation) of a left perturbation exp(delta) * T.
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>() = skew(p);
      J.rightCols<3>() = -Eigen::Matrix3d::Identity();
      const Eigen::Matrix<double, 6, 3> JtI = J.transpose() * information;
      H.noalias() += JtI * J;
      g.noalias() += JtI * residual;
      ++pairs;
    }
    result.correspondences = pairs;
    if (pairs < 6) return result;  // not enough pairs to constrain six degrees of freedom
    const Vector6d delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) return result;
    const Eigen::Vector3d rotation = delta.head<3>(), translation = delta.tail<3>();
    Eigen::Isometry3d update = Eigen::Isometry3d::Identity();
    if (rotation.norm() > 0) {
      update.linear() =
          Eigen::AngleAxisd(rotation.norm(), rotation.normalized()).toRotationMatrix();
    }
    update.translation() = translation;
    result.T_target_source = update * result.T_target_source;
    if (rotation.norm() < settings.rotation_epsilon_rad &&
        translation.norm() < settings.translation_epsilon_m) {
      result.converged = true;
      return result;
    }
  }
  return result;
}

}  // namespace lidarpr::recognition
