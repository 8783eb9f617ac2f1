#pragma once
/// \file
/// What a dataset's scans look like through the projection pipeline (`lidarpr dataset
/// stats`): point counts before and after preprocessing, the height and intensity of the
/// points the projections see, how much of the BEV and polar images they fill, the
/// curvature on occupied BEV pixels and the depth-edge texture of the range image. Used to
/// compare a dataset with another (the simulator's worlds with real KITTI scans, a user's
/// data with KITTI), distribution by distribution.

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "data/scan.h"
#include "data/sensor_model.h"
#include "projection/projection_config.h"
#include "projection/projector.h"

namespace lidarpr::data {
class Sequence;
}

namespace lidarpr::projection {

/// The measured quantities. Per scan: one value per scan; per ROI point and per occupied
/// BEV pixel: pooled values (subsampled evenly, see StatisticsOptions::samples).
enum class Statistic {
  kPoints,           ///< points in the raw scan
  kRoiPoints,        ///< points left by preprocessing (range limits, ground removal, ROI, voxels)
  kRoiShare,         ///< ROI points / raw points
  kRoiAboveZero,     ///< share of the ROI points with z > 0 (above the sensor)
  kBevOccupancy,     ///< share of BEV pixels holding a point
  kPolarOccupancy,   ///< share of polar pixels holding a point
  kRangeDepthEdges,  ///< share of occupied range-image pixels next to a depth edge
  kRoiZ,             ///< z of each ROI point [m]
  kRoiIntensity,     ///< intensity of each ROI point
  kBevZ,             ///< z of each occupied BEV pixel (its last point, as the paper) [m]
  kBevIntensity,     ///< intensity of each occupied BEV pixel
  kBevCurvature,     ///< curvature (min-max normalised per scan) of each occupied BEV pixel
};
inline constexpr std::size_t kStatisticCount = 12;

/// What one value of a statistic counts: "scan", "ROI point" or "BEV pixel".
std::string statistic_unit(Statistic statistic);
/// Table label, e.g. "points left by preprocessing (ROI)".
std::string statistic_label(Statistic statistic);
/// JSON key, e.g. "roi_points".
std::string statistic_key(Statistic statistic);
/// All statistics in table order.
std::array<Statistic, kStatisticCount> all_statistics();

struct StatisticsOptions {
  int image_size = 128;           ///< BEV and polar side [px] (per-scan extent, as the paper)
  int range_columns = 512;        ///< Range-image columns; rows = the sensor's beams
  double depth_edge_ratio = 0.1;  ///< Neighbouring ranges differing by more than this share
                                  ///< of the nearer one make a depth edge
  std::size_t frames = 32;        ///< Frames per sequence, evenly spaced; 0 = every frame
  std::size_t samples = 200'000;  ///< Pooled values kept per statistic and sequence
};

/// The values one scan contributes, per statistic (one for the per-scan statistics).
using ScanMeasurement = std::array<std::vector<float>, kStatisticCount>;

/// Measures scans with one preprocessing and sensor (thread-safe: measure() is const).
class ScanStatistician {
 public:
  /// Throws lidarpr::Error for an image size < 2, range_columns < 2 or depth_edge_ratio <= 0.
  ScanStatistician(PreprocessConfig preprocess, data::SensorModel sensor,
                   StatisticsOptions options);

  ScanMeasurement measure(const data::Scan& scan) const;
  const StatisticsOptions& options() const { return options_; }

 private:
  PreprocessConfig preprocess_;
  data::SensorModel sensor_;
  StatisticsOptions options_;
  Projector bev_, polar_, range_;
};

/// Pooled values of every statistic over a set of scans.
struct DatasetStatistics {
  std::string label;  ///< e.g. "kitti/00" or "all"
  std::size_t scans = 0;
  ScanMeasurement values;

  const std::vector<float>& of(Statistic statistic) const {
    return values[static_cast<std::size_t>(statistic)];
  }
  /// Appends one scan, keeping at most `per_scan_limit` evenly spaced values of each pooled
  /// statistic.
  void add(const ScanMeasurement& scan, std::size_t per_scan_limit);
  /// Appends every value of `other` (pooling sequences).
  void merge(const DatasetStatistics& other);
};

/// Measures options.frames evenly spaced frames of `sequence` (every frame when it has
/// fewer), calling `advance` after each scan. Scans are read and measured on `threads`
/// threads; the result does not depend on the thread count.
DatasetStatistics measure_sequence(const data::Sequence& sequence,
                                   const ScanStatistician& statistician, int threads = 1,
                                   const std::function<void()>& advance = {});

/// Frame indices measure_sequence uses: `wanted` evenly spaced of `size` (all when 0 or
/// more than there are), first and last included.
std::vector<std::size_t> evenly_spaced_frames(std::size_t size, std::size_t wanted);

}  // namespace lidarpr::projection
