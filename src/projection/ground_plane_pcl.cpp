// RANSAC ground removal: the projection module's one translation unit that includes PCL
// (its headers are heavy); recognition's geometric_verification_pcl.cpp and sim's
// pcd_writer.cpp are the others.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>

#include <cmath>

#include "core/error.h"
#include "projection/preprocess.h"

namespace lidarpr::projection {

std::vector<std::uint8_t> ransac_ground_mask(const std::vector<data::Point>& points,
                                             const GroundConfig& config) {
  if (!(config.ransac_distance > 0)) {
    fail("preprocess.ground.ransac_distance must be > 0 [m], got {}", config.ransac_distance);
  }
  if (config.ransac_iterations < 1) {
    fail("preprocess.ground.ransac_iterations must be >= 1, got {}", config.ransac_iterations);
  }
  std::vector<std::uint8_t> mask(points.size(), 0);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  std::vector<std::size_t> source;  // cloud index -> points index (finite points only)
  cloud->reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    cloud->push_back(pcl::PointXYZ(p.x, p.y, p.z));
    source.push_back(i);
  }
  if (cloud->size() < 3) return mask;
  // PCL seeds its sampler with a fixed value (random = false): the same cloud always gives
  // the same plane.
  auto model =
      std::make_shared<pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>>(cloud, false);
  model->setAxis(Eigen::Vector3f(0, 0, 1));
  model->setEpsAngle(config.ransac_max_tilt_deg * M_PI / 180.0);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, config.ransac_distance);
  ransac.setMaxIterations(config.ransac_iterations);
  if (!ransac.computeModel()) return mask;
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  for (const auto index : inliers) mask[source[static_cast<std::size_t>(index)]] = 1;
  return mask;
}

}  // namespace lidarpr::projection
