#pragma once
/// \file
/// The tuples of one epoch, in training order, with the yaw of every image drawn up front,
/// so that the loader's threads assemble exactly the same batches whatever their timing
/// and a resumed run replays the same epoch. Torch-free.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "train/frame_source.h"
#include "train/mining.h"
#include "train/train_config.h"
#include "train/tuples.h"

namespace lidarpr::train {

/// One image to load: a pool frame, rotated by `yaw_rad` about +z, its points perturbed
/// when `points` is active.
struct ImageRequest {
  std::size_t frame = 0;
  double yaw_rad = 0.0;  ///< [rad]
  PointPerturbation points;
};

struct EpochPlan {
  int epoch = 0;
  std::vector<Tuple> tuples;
  /// yaw_rad[t][i]: yaw of image i (0 anchor, 1 positive, 2.. negatives) of tuple t [rad].
  std::vector<std::vector<double>> yaw_rad;
  /// point_seed[t][i]: seed of image i's point perturbation (0: none).
  std::vector<std::vector<std::uint64_t>> point_seed;
  double point_dropout = 0.0;   ///< train.augment.point_dropout
  double point_jitter_m = 0.0;  ///< train.augment.point_jitter_m

  /// Optimiser steps of the epoch with `batch_tuples` tuples each (the last may be short).
  std::size_t steps(std::size_t batch_tuples) const {
    return (tuples.size() + batch_tuples - 1) / batch_tuples;
  }
  /// Images of step `step`: for each of its tuples anchor, positive, negatives.
  std::vector<ImageRequest> step_images(std::size_t step, std::size_t batch_tuples) const;
  /// Tuples [first, last) of step `step`.
  std::pair<std::size_t, std::size_t> step_range(std::size_t step, std::size_t batch_tuples) const;
};

/// Plans epoch `epoch`: the mined tuples when `mined` holds some, otherwise a random tuple
/// per anchor; then shuffled, and a yaw drawn in [rotation_min_rad, rotation_max_rad) for
/// the anchor (every image with rotate_all), and with point dropout or jitter on, a
/// perturbation seed for the same images. Draws from `rng` only (nothing extra when the
/// point augmentation is off, so such runs repeat those made before it existed).
EpochPlan plan_epoch(const TupleSampler& sampler, const MiningState& mined,
                     const AugmentConfig& augment, int epoch, Rng& rng);

}  // namespace lidarpr::train
