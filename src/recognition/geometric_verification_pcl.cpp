// The only translation unit of the recognition module that includes PCL.
#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "core/error.h"
#include "recognition/geometric_verification.h"

namespace lidarpr::recognition {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

/// PCL's console quiet while lidarpr registers: its registration prints "Not enough
/// correspondences found" as an error to stderr for what is, here, an ordinary outcome (the
/// candidate is not the place), which the result reports and lidarpr logs at debug level.
/// The host's own verbosity is restored when the last registration in flight ends, so a
/// SLAM system using PCL itself keeps its messages.
class QuietPclConsole {
 public:
  QuietPclConsole() {
    std::lock_guard<std::mutex> lock(mutex());
    if (active()++ == 0) {
      previous() = pcl::console::getVerbosityLevel();
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
  }
  ~QuietPclConsole() {
    std::lock_guard<std::mutex> lock(mutex());
    if (--active() == 0) pcl::console::setVerbosityLevel(previous());
  }
  QuietPclConsole(const QuietPclConsole&) = delete;
  QuietPclConsole& operator=(const QuietPclConsole&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static int& active() {
    static int count = 0;
    return count;
  }
  static pcl::console::VERBOSITY_LEVEL& previous() {
    static pcl::console::VERBOSITY_LEVEL level = pcl::console::L_INFO;
    return level;
  }
};

Cloud::Ptr to_pcl(const VerificationCloud& cloud) {
  Cloud::Ptr out(new Cloud);
  out->resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    (*out)[i].x = cloud.xyz[3 * i];
    (*out)[i].y = cloud.xyz[3 * i + 1];
    (*out)[i].z = cloud.xyz[3 * i + 2];
  }
  out->width = static_cast<std::uint32_t>(out->size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

/// Overlap and fitness of `source` moved by `T` onto `target` (config.inlier_distance_m).
void score(const Cloud::Ptr& source, const Cloud::Ptr& target, const Eigen::Matrix4f& T,
           const VerificationConfig& config, VerificationResult& result) {
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(target);
  Cloud moved;
  pcl::transformPointCloud(*source, moved, T);
  const double limit = config.inlier_distance_m * config.inlier_distance_m;
  std::vector<int> index(1);
  std::vector<float> squared(1);
  std::size_t inliers = 0;
  double sum = 0;
  for (const auto& p : moved) {
    if (tree.nearestKSearch(p, 1, index, squared) == 1 && squared[0] <= limit) {
      ++inliers;
      sum += squared[0];
    }
  }
  result.overlap =
      moved.empty() ? 0.0 : static_cast<double>(inliers) / static_cast<double>(moved.size());
  result.fitness =
      inliers > 0 ? sum / static_cast<double>(inliers) : std::numeric_limits<double>::infinity();
}

template <typename Registration>
VerificationResult register_with(Registration& registration, const VerificationCloud& query,
                                 const VerificationCloud& candidate,
                                 const Eigen::Isometry3d& initial,
                                 const VerificationConfig& config) {
  const Cloud::Ptr source = to_pcl(query), target = to_pcl(candidate);
  registration.setInputSource(source);
  registration.setInputTarget(target);
  registration.setMaxCorrespondenceDistance(config.max_correspondence_m);
  registration.setMaximumIterations(config.max_iterations);
  registration.setTransformationEpsilon(1e-8);
  registration.setEuclideanFitnessEpsilon(1e-8);
  Cloud aligned;
  {
    const QuietPclConsole quiet;
    registration.align(aligned, initial.matrix().cast<float>());
  }
  VerificationResult result;
  result.converged = registration.hasConverged();
  if (!result.converged) {
    spdlog::debug("verification: registration of {} onto {} points did not converge",
                  source->size(), target->size());
  }
  const Eigen::Matrix4f T = registration.getFinalTransformation();
  result.T_candidate_query.matrix() = T.cast<double>();
  score(source, target, T, config, result);
  result.accepted = result.converged && result.overlap >= config.min_overlap &&
                    result.fitness <= config.max_fitness;
  return result;
}

}  // namespace

VerificationCloud verification_cloud(const data::Scan& scan, double voxel_size_m) {
  Cloud::Ptr points(new Cloud);
  points->reserve(scan.size());
  for (const auto& p : scan.points) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      points->push_back(pcl::PointXYZ(p.x, p.y, p.z));
    }
  }
  Cloud filtered;
  const Cloud* kept = points.get();
  if (voxel_size_m > 0 && !points->empty()) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(points);
    const auto leaf = static_cast<float>(voxel_size_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(filtered);
    kept = &filtered;
  }
  VerificationCloud out;
  out.xyz.reserve(kept->size() * 3);
  for (const auto& p : *kept) {
    out.xyz.push_back(p.x);
    out.xyz.push_back(p.y);
    out.xyz.push_back(p.z);
  }
  return out;
}

VerificationResult verify(const VerificationCloud& query, const VerificationCloud& candidate,
                          const Eigen::Isometry3d& initial_T_candidate_query,
                          const VerificationConfig& config) {
  if (query.size() == 0 || candidate.size() == 0) {
    fail("geometric verification needs two clouds with points (got {} and {})", query.size(),
         candidate.size());
  }
  switch (config.method) {
    case VerificationMethod::kIcp: {
      pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
      return register_with(icp, query, candidate, initial_T_candidate_query, config);
    }
    case VerificationMethod::kGicp: {
      pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
      return register_with(gicp, query, candidate, initial_T_candidate_query, config);
    }
    case VerificationMethod::kNone:
      break;
  }
  fail("geometric verification was asked for with loop.policy.verification.method none");
}

}  // namespace lidarpr::recognition
