#include "projection/scan_statistics.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "core/distribution.h"
#include "core/error.h"
#include "core/parallel_for.h"
#include "data/sequence.h"
#include "projection/preprocess.h"

namespace lidarpr::projection {
namespace {

struct Descriptor {
  Statistic statistic;
  const char* key;
  const char* label;
  const char* unit;
};

constexpr std::array<Descriptor, kStatisticCount> kDescriptors = {{
    {Statistic::kPoints, "points", "points in the scan", "scan"},
    {Statistic::kRoiPoints, "roi_points", "points left by preprocessing (ROI)", "scan"},
    {Statistic::kRoiShare, "roi_share", "share of the scan left in the ROI", "scan"},
    {Statistic::kRoiAboveZero, "roi_above_zero", "share of ROI points above z = 0", "scan"},
    {Statistic::kBevOccupancy, "bev_occupancy", "share of BEV pixels occupied", "scan"},
    {Statistic::kPolarOccupancy, "polar_occupancy", "share of polar pixels occupied", "scan"},
    {Statistic::kRangeDepthEdges, "range_depth_edges",
     "share of range-image pixels at a depth edge", "scan"},
    {Statistic::kRoiZ, "roi_z", "z of ROI points [m]", "ROI point"},
    {Statistic::kRoiIntensity, "roi_intensity", "intensity of ROI points", "ROI point"},
    {Statistic::kBevZ, "bev_z", "z on occupied BEV pixels [m]", "BEV pixel"},
    {Statistic::kBevIntensity, "bev_intensity", "intensity on occupied BEV pixels", "BEV pixel"},
    {Statistic::kBevCurvature, "bev_curvature", "curvature on occupied BEV pixels", "BEV pixel"},
}};

const Descriptor& descriptor(Statistic statistic) {
  return kDescriptors[static_cast<std::size_t>(statistic)];
}

bool per_scan(Statistic statistic) {
  return std::string(descriptor(statistic).unit) == "scan";
}

// The projections' own geometry (pixels() is all that is used: channels do not matter).
ProjectionConfig statistics_projections(const StatisticsOptions& options) {
  ProjectionConfig config;
  config.bev.height = config.bev.width = options.image_size;
  config.bev.extent = Extent::kPerScan;
  config.polar.height = config.polar.width = options.image_size;
  config.polar.extent = Extent::kPerScan;
  config.range.width = config.range.native_width = options.range_columns;
  return config;
}

const StatisticsOptions& checked(const StatisticsOptions& options) {
  if (options.image_size < 2) fail("stats: image size must be >= 2 px, got {}", options.image_size);
  if (options.range_columns < 2) {
    fail("stats: range-image columns must be >= 2, got {}", options.range_columns);
  }
  if (!(options.depth_edge_ratio > 0)) {
    fail("stats: depth-edge ratio must be > 0, got {}", options.depth_edge_ratio);
  }
  return options;
}

// Index of the last point (scan order) in every pixel, -1 when empty: the paper's
// "last write wins" rasterisation.
std::vector<std::int32_t> last_point_per_pixel(const std::vector<std::int32_t>& pixel_of_point,
                                               std::size_t pixels) {
  std::vector<std::int32_t> last(pixels, -1);
  for (std::size_t i = 0; i < pixel_of_point.size(); ++i) {
    if (pixel_of_point[i] >= 0)
      last[static_cast<std::size_t>(pixel_of_point[i])] = static_cast<std::int32_t>(i);
  }
  return last;
}

float occupancy(const std::vector<std::int32_t>& last) {
  const auto filled =
      std::count_if(last.begin(), last.end(), [](std::int32_t i) { return i >= 0; });
  return static_cast<float>(static_cast<double>(filled) / static_cast<double>(last.size()));
}

// Share of occupied pixels with an occupied 4-neighbour (columns wrap around) whose
// nearest range differs by more than `ratio` of the nearer of the two.
float depth_edge_share(const std::vector<std::int32_t>& pixel_of_point,
                       const std::vector<float>& range, int rows, int columns, double ratio) {
  std::vector<float> nearest(static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns),
                             INFINITY);
  for (std::size_t i = 0; i < pixel_of_point.size(); ++i) {
    if (pixel_of_point[i] < 0) continue;
    float& r = nearest[static_cast<std::size_t>(pixel_of_point[i])];
    r = std::min(r, range[i]);
  }
  std::vector<std::uint8_t> edge(nearest.size(), 0);
  std::size_t occupied = 0;
  const auto at = [&](int row, int col) {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(columns) +
           static_cast<std::size_t>(col);
  };
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < columns; ++col) {
      const std::size_t here = at(row, col);
      if (!std::isfinite(nearest[here])) continue;
      ++occupied;
      const std::size_t neighbours[2] = {at(row, (col + 1) % columns),
                                         row + 1 < rows ? at(row + 1, col) : here};
      for (const std::size_t other : neighbours) {
        if (other == here || !std::isfinite(nearest[other])) continue;
        const float a = nearest[here], b = nearest[other];
        if (std::abs(a - b) > ratio * std::min(a, b)) edge[here] = edge[other] = 1;
      }
    }
  }
  if (occupied == 0) return 0.0f;
  const auto edges = std::count(edge.begin(), edge.end(), std::uint8_t{1});
  return static_cast<float>(static_cast<double>(edges) / static_cast<double>(occupied));
}

}  // namespace

std::string statistic_unit(Statistic statistic) {
  return descriptor(statistic).unit;
}
std::string statistic_label(Statistic statistic) {
  return descriptor(statistic).label;
}
std::string statistic_key(Statistic statistic) {
  return descriptor(statistic).key;
}

std::array<Statistic, kStatisticCount> all_statistics() {
  std::array<Statistic, kStatisticCount> out{};
  for (std::size_t i = 0; i < kStatisticCount; ++i) out[i] = kDescriptors[i].statistic;
  return out;
}

ScanStatistician::ScanStatistician(PreprocessConfig preprocess, data::SensorModel sensor,
                                   StatisticsOptions options)
    : preprocess_(std::move(preprocess)),
      sensor_(std::move(sensor)),
      options_(checked(options)),
      bev_(ProjectionKind::kBev, statistics_projections(options_), sensor_),
      polar_(ProjectionKind::kPolar, statistics_projections(options_), sensor_),
      range_(ProjectionKind::kRange, statistics_projections(options_), sensor_) {}

ScanMeasurement ScanStatistician::measure(const data::Scan& scan) const {
  const ProcessedScan roi = projection::preprocess(scan, preprocess_, sensor_, true);
  ScanMeasurement out;
  auto values = [&out](Statistic s) -> std::vector<float>& {
    return out[static_cast<std::size_t>(s)];
  };
  const auto n = static_cast<float>(roi.size());
  values(Statistic::kPoints).push_back(static_cast<float>(scan.size()));
  values(Statistic::kRoiPoints).push_back(n);
  values(Statistic::kRoiShare).push_back(scan.empty() ? 0.0f : n / static_cast<float>(scan.size()));
  std::size_t above = 0;
  for (const auto& p : roi.points) {
    above += p.z > 0 ? 1 : 0;
    values(Statistic::kRoiZ).push_back(p.z);
    values(Statistic::kRoiIntensity).push_back(p.intensity);
  }
  values(Statistic::kRoiAboveZero)
      .push_back(roi.size() == 0 ? 0.0f : static_cast<float>(above) / n);

  const auto bev_side = static_cast<std::size_t>(options_.image_size);
  const auto bev_last = last_point_per_pixel(bev_.pixels(roi), bev_side * bev_side);
  values(Statistic::kBevOccupancy).push_back(occupancy(bev_last));
  for (const std::int32_t i : bev_last) {
    if (i < 0) continue;
    const auto point = static_cast<std::size_t>(i);
    values(Statistic::kBevZ).push_back(roi.points[point].z);
    values(Statistic::kBevIntensity).push_back(roi.points[point].intensity);
    values(Statistic::kBevCurvature).push_back(roi.curvature[point]);
  }
  values(Statistic::kPolarOccupancy)
      .push_back(occupancy(last_point_per_pixel(polar_.pixels(roi), bev_side * bev_side)));
  values(Statistic::kRangeDepthEdges)
      .push_back(depth_edge_share(range_.pixels(roi), roi.range, range_.spec().native_height,
                                  range_.spec().native_width, options_.depth_edge_ratio));
  return out;
}

void DatasetStatistics::add(const ScanMeasurement& scan, std::size_t per_scan_limit) {
  ++scans;
  for (const auto statistic : all_statistics()) {
    const auto& in = scan[static_cast<std::size_t>(statistic)];
    auto& pool = values[static_cast<std::size_t>(statistic)];
    if (per_scan(statistic)) {
      pool.insert(pool.end(), in.begin(), in.end());
    } else {
      const auto kept = evenly_spaced_sample(in, per_scan_limit);
      pool.insert(pool.end(), kept.begin(), kept.end());
    }
  }
}

void DatasetStatistics::merge(const DatasetStatistics& other) {
  scans += other.scans;
  for (std::size_t i = 0; i < kStatisticCount; ++i) {
    values[i].insert(values[i].end(), other.values[i].begin(), other.values[i].end());
  }
}

std::vector<std::size_t> evenly_spaced_frames(std::size_t size, std::size_t wanted) {
  std::vector<std::size_t> frames;
  if (wanted == 0 || wanted >= size) {
    for (std::size_t i = 0; i < size; ++i) frames.push_back(i);
    return frames;
  }
  if (wanted == 1) return {0};
  for (std::size_t k = 0; k < wanted; ++k) frames.push_back(k * (size - 1) / (wanted - 1));
  return frames;
}

DatasetStatistics measure_sequence(const data::Sequence& sequence,
                                   const ScanStatistician& statistician, int threads,
                                   const std::function<void()>& advance) {
  const auto frames = evenly_spaced_frames(sequence.size(), statistician.options().frames);
  std::vector<ScanMeasurement> measured(frames.size());
  std::mutex advance_mutex;
  parallel_for(frames.size(), static_cast<unsigned>(std::max(1, threads)), [&](std::size_t k) {
    measured[k] = statistician.measure(sequence.load_scan(frames[k]));
    std::lock_guard<std::mutex> lock(advance_mutex);
    if (advance) advance();
  });

  DatasetStatistics out;
  out.label = sequence.id();
  const std::size_t per_scan_limit = std::max<std::size_t>(
      1, statistician.options().samples / std::max<std::size_t>(1, frames.size()));
  for (const auto& scan : measured) out.add(scan, per_scan_limit);
  return out;
}

}  // namespace lidarpr::projection
