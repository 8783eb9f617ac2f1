#pragma once
/// \file
/// Yaw augmentation of a projected image on its tensor alone, for pretraining, where
/// re-projecting a scan per image (train.augment.rotation's way for BEV and per-scan
/// extents) costs more than the step. A turn of the sensor about its z axis is a circular
/// column roll of a range or polar image (exact for range, and for polar with a fixed
/// extent; a per-scan polar extent spans nearly the full circle, so close) and, for a
/// square BEV image, a quarter turn of the grid (exact, per-scan extents included: the
/// scan's x and y bounds swap with the axes). The front view has no such turn: its
/// azimuth window would move onto scene the image does not hold. Torch-free.

#include <cstdint>

#include "core/rng.h"
#include "projection/types.h"
#include "train/frame_source.h"

namespace lidarpr::train {

enum class TensorYaw {
  kNone,         ///< The image cannot turn on its tensor (front view, non-square BEV)
  kColumnRoll,   ///< Range and polar: azimuth runs along the columns
  kQuarterTurn,  ///< Square BEV: multiples of 90 degrees
};

/// How images of projection `kind` and `shape` turn on their tensor.
TensorYaw tensor_yaw_of(projection::ProjectionKind kind, const ImageShape& shape);

/// A uniformly drawn turn: a column shift in [0, width) for a roll, a number of quarter
/// turns in [0, 4) for a quarter turn, 0 for none.
int random_turn(TensorYaw yaw, const ImageShape& shape, Rng& rng);

/// Writes `in` ([C, H, W] row-major, shape.elements() floats) turned by `turn` to `out`
/// (a different buffer of the same size). Roll: out(c, y, (x + turn) mod W) = in(c, y, x),
/// as projection::roll_columns. Quarter turn: `turn` counter-clockwise quarter turns on
/// screen (columns along +x, rows along -y, so a counter-clockwise yaw of the sensor frame),
/// one being out(c, W - 1 - x, y) = in(c, y, x). None copies.
void turn_image(const float* in, const ImageShape& shape, TensorYaw yaw, int turn, float* out);

}  // namespace lidarpr::train
