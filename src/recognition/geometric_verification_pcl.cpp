// The only translation unit of the recognition module that includes PCL: its ICP and GICP.
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <spdlog/spdlog.h>

#include <mutex>

#include "core/error.h"
#include "recognition/pcl_registration.h"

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

template <typename Registration>
PclRegistration register_with(Registration& registration, const VerificationCloud& query,
                              const VerificationCloud& candidate, const Eigen::Isometry3d& initial,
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
  PclRegistration result;
  result.converged = registration.hasConverged();
  if (!result.converged) {
    spdlog::debug("verification: registration of {} onto {} points did not converge",
                  source->size(), target->size());
  }
  const Eigen::Matrix4f T = registration.getFinalTransformation();
  result.T_candidate_query.matrix() = T.cast<double>();
  return result;
}

}  // namespace

PclRegistration register_with_pcl(const VerificationCloud& query,
                                  const VerificationCloud& candidate,
                                  const Eigen::Isometry3d& initial_T_candidate_query,
                                  const VerificationConfig& config) {
  if (config.method == VerificationMethod::kIcp) {
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    return register_with(icp, query, candidate, initial_T_candidate_query, config);
  }
  LIDARPR_CHECK(config.method == VerificationMethod::kGicp, "PCL registration for method {}",
                static_cast<int>(config.method));
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  return register_with(gicp, query, candidate, initial_T_candidate_query, config);
}

}  // namespace lidarpr::recognition
