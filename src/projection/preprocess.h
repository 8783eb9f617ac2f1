#pragma once
/// \file
/// Preprocessing of a raw scan (sensor frame) into the cloud the projections read:
/// range limits, ground removal, ROI box, voxel downsampling and per-point curvature,
/// in that order (PreprocessConfig).

#include <cstdint>
#include <optional>
#include <vector>

#include "data/scan.h"
#include "data/sensor_model.h"
#include "projection/projection_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

/// Beam row of each point (0 = highest beam), used by the fast curvature grid:
/// - from `scan.ring` through the sensor's top-down order, when the scan has rings and
///   every ring id is a laser of `sensor`;
/// - else recovered from the storage order when that yields exactly sensor.rings() rings
///   (KITTI stores laser by laser, top beam first, each ring starting at azimuth 0 and
///   turning counter-clockwise: a ring starts where the azimuth crosses from negative to
///   non-negative in front of the sensor);
/// - else the beam nearest in elevation (BeamTable).
std::vector<std::uint16_t> beam_rows(const data::Scan& scan, const data::SensorModel& sensor);

/// Ring index of each point recovered from the storage order (see beam_rows); nullopt
/// unless exactly `expected_rings` rings are found.
std::optional<std::vector<std::uint16_t>> rings_from_order(const std::vector<data::Point>& points,
                                                           int expected_rings);

/// Every step but the curvature. Non-finite points are dropped.
ProcessedScan select_points(const data::Scan& scan, const PreprocessConfig& config,
                            const data::SensorModel& sensor);

/// Voxel-grid downsampling: one point per occupied voxel of edge `voxel_size` [m] with the
/// mean position and intensity of its points (beam row of the voxel's first point), in
/// order of first occurrence.
void voxel_downsample(ProcessedScan& scan, double voxel_size);

/// Fills scan.azimuth and scan.elevation_deg (done by select_points).
void compute_angles(ProcessedScan& scan);

/// select_points, then curvature when `with_curvature`.
ProcessedScan preprocess(const data::Scan& scan, const PreprocessConfig& config,
                         const data::SensorModel& sensor, bool with_curvature = true);

/// Mask (1 = ground) of the inliers of the dominant near-horizontal plane found by RANSAC
/// (PCL, fixed internal seed: deterministic). All zeros when no plane is found.
std::vector<std::uint8_t> ransac_ground_mask(const std::vector<data::Point>& points,
                                             const GroundConfig& config);

}  // namespace lidarpr::projection
