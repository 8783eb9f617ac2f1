#pragma once
/// \file
/// The four projections of a preprocessed scan (paper, Methods; formulas in
/// docs/projections.md). A Projector is built once from its config section and the
/// sensor's beam table, then projects any number of scans (thread-safe: project() is const).

#include <cstdint>
#include <vector>

#include "data/sensor_model.h"
#include "projection/beam_table.h"
#include "projection/projection_config.h"
#include "projection/types.h"

namespace lidarpr::projection {

/// One projection's parameters, resolved from its config section.
struct ProjectionSpec {
  ProjectionKind kind = ProjectionKind::kBev;
  std::vector<Channel> channels;
  int height = 0, width = 0;                ///< Output tensor size [px]
  int native_height = 0, native_width = 0;  ///< Raster before resizing [px]
  Extent extent = Extent::kPerScan;         ///< BEV and polar only
  double extent_m = 0;                      ///< [m] BEV half side / polar max radius (kFixed)
  Collision collision = Collision::kLast;
  Normalisation normalisation = Normalisation::kPerFrame;
  double z_min = 0, z_max = 0, intensity_max = 1, max_range = 1, density_max = 1;
  double fov_min_deg = 0, fov_max_deg = 0, min_range = 0;  ///< Front view only
};

/// Resolves and validates the section of `kind`; `beam_rows` is the sensor's number of
/// beams (native height of range and front). Throws lidarpr::Error naming the key.
ProjectionSpec make_spec(ProjectionKind kind, const ProjectionConfig& config, int beam_rows);

bool projection_enabled(ProjectionKind kind, const ProjectionConfig& config);
std::vector<ProjectionKind> enabled_projections(const ProjectionConfig& config);
/// True when an enabled projection has a curvature channel (else curvature is skipped).
bool needs_curvature(const ProjectionConfig& config);

class Projector {
 public:
  Projector(ProjectionKind kind, const ProjectionConfig& config, const data::SensorModel& sensor);

  const ProjectionSpec& spec() const { return spec_; }

  /// Native-raster pixel (row * native_width + col) of every point, -1 when the point
  /// falls outside the image, for the scan rotated by `yaw_rad` about +z
  /// (x' = x cos - y sin, y' = x sin + y cos).
  std::vector<std::int32_t> pixels(const ProcessedScan& scan, double yaw_rad = 0) const;

  /// The tensor [C, height, width] float32 in [0, 1] of the scan rotated by `yaw_rad`.
  /// Rotation is exact and costs one projection: polar (fixed extent) and range shift
  /// their columns by yaw * W / (2 pi) before flooring, BEV rotates pixel coordinates
  /// about the sensor, front view re-selects its azimuth window.
  Image project(const ProcessedScan& scan, double yaw_rad = 0) const;

  /// Native raster before resizing (same values as project() when no resize is needed).
  Image project_native(const ProcessedScan& scan, double yaw_rad = 0) const;

 private:
  ProjectionSpec spec_;
  BeamTable beams_;
};

/// Rotates an already projected (e.g. cached) tensor by yaw in the projection's own
/// geometry: range and polar with fixed extent roll their columns by
/// round(yaw * width / (2 pi)) (exact for multiples of 2 pi / width when native_width ==
/// width); BEV with fixed extent rotates about the sensor pixel (the image centre) with
/// nearest-neighbour sampling (approximate: pixel corners move). Throws lidarpr::Error for
/// per-scan extents and the front view, whose rotated image needs re-projection.
Image rotate_projected(const Image& image, const ProjectionSpec& spec, double yaw_rad);

/// Rolls columns: out(c, y, (x + shift) mod W) = in(c, y, x).
Image roll_columns(const Image& image, int shift);

/// Bilinear resize of every channel (OpenCV INTER_LINEAR) to height x width.
Image resize_image(const Image& image, int height, int width);

}  // namespace lidarpr::projection
