#include "train/cache_source.h"

#include <cstring>

#include "core/error.h"
#include "train/point_perturbation.h"

namespace lidarpr::train {

CacheFrameSource::CacheFrameSource(projection::ProjectionCache cache,
                                   projection::ProjectionKind kind,
                                   const projection::CacheSettings& settings,
                                   const data::Sequence& sequence, std::size_t count)
    : cache_(std::move(cache)), kind_(kind), sequence_(sequence), count_(count) {
  if (cache_.size() < count) {
    fail("projection cache {} holds {} frames, the training needs {}", cache_.path().string(),
         cache_.size(), count);
  }
  const auto dims = cache_.shape();
  shape_ = {dims[0], dims[1], dims[2]};
  spec_ = projection::make_spec(kind, settings.projection, sequence.sensor().rings());
  in_cache_ =
      kind == projection::ProjectionKind::kRange ||
      (kind == projection::ProjectionKind::kPolar && spec_.extent == projection::Extent::kFixed);
  // Also needed by in-cache rotations once point augmentation asks for re-projection.
  projector_ = std::make_unique<projection::ScanProjector>(settings.preprocess, settings.projection,
                                                           sequence.sensor());
}

projection::Image CacheFrameSource::reproject(const data::Scan& scan, std::size_t index,
                                              double yaw_rad) const {
  // Only this source's projection: the other enabled ones would be thrown away.
  return with_context(
      fmt::format("re-projecting frame {} rotated by {:.3f} rad", index, yaw_rad),
      [&] { return projector_->projector(kind_).project(projector_->preprocess(scan), yaw_rad); });
}

void CacheFrameSource::copy_checked(const projection::Image& image, std::size_t index,
                                    float* out) const {
  if (image.channels != shape_.channels || image.height != shape_.height ||
      image.width != shape_.width) {
    fail("rotated frame {} has shape [{}, {}, {}] but the cache {} holds [{}, {}, {}]", index,
         image.channels, image.height, image.width, cache_.path().string(), shape_.channels,
         shape_.height, shape_.width);
  }
  std::memcpy(out, image.data.data(), image.data.size() * sizeof(float));
}

void CacheFrameSource::read(std::size_t index, double yaw_rad, float* out) const {
  LIDARPR_CHECK(index < count_, "frame {} of {}", index, count_);
  if (yaw_rad == 0.0) {
    cache_.read(index, out);
    return;
  }
  projection::Image image;
  if (in_cache_) {
    image.channels = shape_.channels;
    image.height = shape_.height;
    image.width = shape_.width;
    image.data = cache_.read(index);
    image = projection::rotate_projected(image, spec_, yaw_rad);
  } else {
    image = reproject(sequence_.load_scan(index), index, yaw_rad);
  }
  copy_checked(image, index, out);
}

void CacheFrameSource::read_perturbed(std::size_t index, double yaw_rad,
                                      const PointPerturbation& points, float* out) const {
  if (!points.active()) {
    read(index, yaw_rad, out);
    return;
  }
  LIDARPR_CHECK(index < count_, "frame {} of {}", index, count_);
  copy_checked(reproject(perturb_points(sequence_.load_scan(index), points), index, yaw_rad), index,
               out);
}

}  // namespace lidarpr::train
