#pragma once
/// \file
/// Where the trainer's images come from: one [C, H, W] float32 tensor per frame of the
/// training frames, optionally rotated about the sensor's z axis. The production source
/// reads the memory-mapped projection cache (train/cache_source.h); tests use in-memory
/// tensors. Torch-free.

#include <cstddef>
#include <cstdint>

#include "core/error.h"

namespace lidarpr::train {

/// Point-level augmentation of one image, applied to its scan before projection: each
/// point dropped with probability `dropout`, its coordinates moved by N(0, jitter_m^2).
struct PointPerturbation {
  double dropout = 0.0;    ///< Share of points dropped, in [0, 1)
  double jitter_m = 0.0;   ///< Standard deviation of the per-coordinate noise [m]
  std::uint64_t seed = 0;  ///< Seeds the draws: one image, one seed, the same perturbation
  bool active() const { return dropout > 0.0 || jitter_m > 0.0; }
};

struct ImageShape {
  int channels = 0;
  int height = 0;
  int width = 0;
  std::size_t elements() const {
    return static_cast<std::size_t>(channels) * static_cast<std::size_t>(height) *
           static_cast<std::size_t>(width);
  }
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Number of frames (index 0..size()-1).
  virtual std::size_t size() const = 0;
  virtual ImageShape shape() const = 0;
  /// Writes frame `index` rotated by `yaw_rad` [rad] (0 = as stored) to `out`
  /// (shape().elements() floats, [C, H, W] row-major, values in [0, 1]). Must be safe to
  /// call from several threads at once.
  virtual void read(std::size_t index, double yaw_rad, float* out) const = 0;
  /// As read(), with the frame's scan perturbed by `points` before it is projected. Sources
  /// without scans (tensors held in memory) refuse an active perturbation.
  virtual void read_perturbed(std::size_t index, double yaw_rad, const PointPerturbation& points,
                              float* out) const {
    if (points.active()) {
      fail(
          "train.augment.point_dropout / point_jitter_m need the scans, but this image source "
          "holds "
          "only tensors");
    }
    read(index, yaw_rad, out);
  }
};

}  // namespace lidarpr::train
