#pragma once
/// \file
/// Where the trainer's images come from: one [C, H, W] float32 tensor per frame of the
/// training frames, optionally rotated about the sensor's z axis. The production source
/// reads the memory-mapped projection cache (train/cache_source.h); tests use in-memory
/// tensors. Torch-free.

#include <cstddef>

namespace lidarpr::train {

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
};

}  // namespace lidarpr::train
