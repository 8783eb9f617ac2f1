#pragma once
/// \file
/// The trainer's images from the memory-mapped projection-tensor cache of one sequence,
/// with rotation augmentation through the projection's own rotation support: range and
/// fixed-extent polar tensors are rotated exactly from the cache (a column roll,
/// rotate_projected); BEV and per-scan-extent views are re-projected from the scan with
/// the yaw (Projector::project(scan, yaw)), since rotating their pixels would move the
/// per-scan extent or resample the grid. Unrotated images always come from the cache.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "data/sequence.h"
#include "projection/cache_builder.h"
#include "projection/cache_file.h"
#include "projection/pipeline.h"
#include "projection/projector.h"
#include "train/frame_source.h"

namespace lidarpr::train {

class CacheFrameSource : public FrameSource {
 public:
  /// Frames [0, count) of `cache`, which holds projection `kind` made with `settings`.
  /// `sequence` (which must outlive this) is used to re-project rotated frames when the
  /// tensor cannot be rotated in place. Throws lidarpr::Error when the cache holds fewer
  /// than `count` frames.
  CacheFrameSource(projection::ProjectionCache cache, projection::ProjectionKind kind,
                   const projection::CacheSettings& settings, const data::Sequence& sequence,
                   std::size_t count);

  std::size_t size() const override { return count_; }
  ImageShape shape() const override { return shape_; }
  void read(std::size_t index, double yaw_rad, float* out) const override;
  /// Re-projects the frame's scan, perturbed by `points`, under the yaw (read() when the
  /// perturbation is off).
  void read_perturbed(std::size_t index, double yaw_rad, const PointPerturbation& points,
                      float* out) const override;

  /// True when rotations come from the cached tensor (no re-projection).
  bool rotates_in_cache() const { return in_cache_; }

 private:
  /// This source's projection of `scan` under the yaw, checked against the cache's shape.
  projection::Image reproject(const data::Scan& scan, std::size_t index, double yaw_rad) const;
  void copy_checked(const projection::Image& image, std::size_t index, float* out) const;

  projection::ProjectionCache cache_;
  projection::ProjectionSpec spec_;
  std::unique_ptr<projection::ScanProjector> projector_;
  projection::ProjectionKind kind_;
  const data::Sequence& sequence_;
  std::size_t count_;
  ImageShape shape_;
  bool in_cache_ = false;
};

}  // namespace lidarpr::train
