#pragma once
// Synthetic training data for the trainer tests: a looping trajectory (revisits on every
// later lap) and images whose content is a smooth function of the position, so that a
// model can learn places from them.

#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <vector>

#include "core/rng.h"
#include "data/ground_truth.h"
#include "train/frame_source.h"
#include "train/train_config.h"

namespace lidarpr::train::testing {

/// The paper's tuple thresholds with frames this close in id excluded as positives (the
/// same pass), so that positives come from later laps.
inline TupleConfig tuples_excluding(int frames) {
  TupleConfig tuples;
  tuples.exclude_frames = frames;
  return tuples;
}

/// `laps` laps of a circle of `radius` [m], `per_lap` frames each, with a little noise.
inline data::FrameSet loop_frames(int laps, int per_lap, double radius, std::uint64_t seed = 7) {
  Rng rng(seed);
  data::FrameSet set;
  for (int lap = 0; lap < laps; ++lap) {
    for (int i = 0; i < per_lap; ++i) {
      const double angle = 2.0 * M_PI * i / per_lap;
      set.positions.emplace_back(radius * std::cos(angle) + rng.normal(0, 0.3),
                                 radius * std::sin(angle) + rng.normal(0, 0.3), 0.0);
      const auto id = static_cast<std::int64_t>(set.frame_ids.size());
      set.frame_ids.push_back(id);
      set.times.push_back(0.1 * static_cast<double>(id));
    }
  }
  return set;
}

/// Images [C, H, W] made of random Gaussian blobs fixed in the world: frame i shows the
/// blobs in a `window_m` x window_m / 2 window around its position (a crude bird's-eye
/// view, one channel per blob size), with per-frame noise `noise`. Rotation rolls the
/// columns (like a polar or range image), which a rotation-robust descriptor must absorb.
class BlobSource : public FrameSource {
 public:
  /// `seed` draws the world (the blobs); `noise_seed` (0: `seed`) the per-frame noise, so
  /// two sessions of one world differ in noise.
  BlobSource(data::FrameSet frames, ImageShape shape, std::uint64_t seed, double noise = 0.05,
             double window_m = 16.0, std::uint64_t noise_seed = 0)
      : frames_(std::move(frames)),
        shape_(shape),
        noise_(noise),
        window_m_(window_m),
        seed_(noise_seed != 0 ? noise_seed : seed) {
    Rng rng(seed);
    for (int b = 0; b < 3000; ++b) {
      blobs_.emplace_back(rng.uniform(-70, 70), rng.uniform(-70, 70));
      weights_.push_back(rng.uniform(0.3, 1.0));
    }
  }
  std::size_t size() const override { return frames_.size(); }
  ImageShape shape() const override { return shape_; }
  void read(std::size_t index, double yaw_rad, float* out) const override {
    reads_ += 1;
    const Eigen::Vector3d& p = frames_.positions.at(index);
    Rng rng = Rng(seed_).derive(index);
    std::vector<std::size_t> near;
    for (std::size_t b = 0; b < blobs_.size(); ++b) {
      if (std::abs(blobs_[b].x() - p.x()) < window_m_ &&
          std::abs(blobs_[b].y() - p.y()) < window_m_)
        near.push_back(b);
    }
    const double pixel = window_m_ / shape_.width;
    const int shift = static_cast<int>(std::lround(yaw_rad * shape_.width / (2 * M_PI)));
    for (int c = 0; c < shape_.channels; ++c) {
      const double sigma2 = 0.5 + 0.75 * c;
      for (int y = 0; y < shape_.height; ++y) {
        for (int x = 0; x < shape_.width; ++x) {
          const double wx = p.x() + (x - shape_.width / 2.0) * pixel;
          const double wy = p.y() + (y - shape_.height / 2.0) * pixel;
          double v = 0.0;
          for (std::size_t b : near) {
            const double dx = wx - blobs_[b].x(), dy = wy - blobs_[b].y();
            v += weights_[b] * std::exp(-(dx * dx + dy * dy) / (2 * sigma2));
          }
          v = std::min(1.0, std::max(0.0, v + noise_ * rng.normal()));
          const int xs = ((x + shift) % shape_.width + shape_.width) % shape_.width;
          out[(static_cast<std::size_t>(c) * shape_.height + y) * shape_.width + xs] =
              static_cast<float>(v);
        }
      }
    }
  }
  mutable std::atomic<std::size_t> reads_{0};

 private:
  data::FrameSet frames_;
  ImageShape shape_;
  double noise_;
  double window_m_;
  std::uint64_t seed_;
  std::vector<Eigen::Vector2d> blobs_;
  std::vector<double> weights_;
};

}  // namespace lidarpr::train::testing
