#pragma once
/// \file
/// Per-point curvature kappa = lambda_3 / (lambda_1 + lambda_2 + lambda_3), lambda_3 the
/// smallest eigenvalue of the covariance of the point's neighbourhood (paper, Methods):
/// ~0 on planes and lines, up to 1/3 for isotropic scatter. Normalised per scan by min-max.
///
/// Two neighbourhoods:
/// - exact: the K nearest neighbours in 3-D (the point itself included), exact, from
///   for_each_k_nearest (nearest_neighbours.h);
/// - fast: the scan's beam x azimuth grid. Each point's candidates are the points in the
///   cells within `fast_row_radius` beam rows and `fast_col_radius` azimuth columns of its
///   own cell, closer than `fast_max_distance` in 3-D; when more than K remain, the K
///   nearest of them are used. O(window) per point, no tree. Its agreement with the exact
///   path on real KITTI scans is in docs/benchmarks.md (section projection).

#include <vector>

#include "data/sensor_model.h"
#include "projection/projection_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

/// Raw (un-normalised) kappa of the covariance of `points` [n, 3]; 0 for fewer than 3
/// points or a zero covariance. Covariance divided by n - 1 (the ratio does not depend on it).
double covariance_curvature(const std::vector<data::Point>& points);

/// Raw kappa per point, exact K-NN path. k is clamped to the number of points.
std::vector<float> curvature_exact(const std::vector<data::Point>& points, int k);

/// Raw kappa per point, fast grid path. `beam_row` per point (0..beam_rows-1);
/// `azimuth` (atan2(y, x) per point, optional) saves recomputing it.
std::vector<float> curvature_fast(const std::vector<data::Point>& points,
                                  const std::vector<std::uint16_t>& beam_row, int beam_rows,
                                  const CurvatureConfig& config, int azimuth_bins,
                                  const std::vector<double>* azimuth = nullptr);

/// Maps values to [0, 1] by min-max in place (all zeros when they are all equal).
void min_max_normalise(std::vector<float>& values);

/// Fills scan.curvature with the configured path, min-max normalised. Throws
/// lidarpr::Error for k < 3 or a bad fast-path window.
void add_curvature(ProcessedScan& scan, const CurvatureConfig& config,
                   const data::SensorModel& sensor);

}  // namespace lidarpr::projection
