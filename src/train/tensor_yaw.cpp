#include "train/tensor_yaw.h"

#include <algorithm>

#include "core/error.h"

namespace lidarpr::train {

TensorYaw tensor_yaw_of(projection::ProjectionKind kind, const ImageShape& shape) {
  switch (kind) {
    case projection::ProjectionKind::kRange:
    case projection::ProjectionKind::kPolar:
      return TensorYaw::kColumnRoll;
    case projection::ProjectionKind::kBev:
      return shape.height == shape.width ? TensorYaw::kQuarterTurn : TensorYaw::kNone;
    case projection::ProjectionKind::kFront:
      return TensorYaw::kNone;
  }
  return TensorYaw::kNone;
}

int random_turn(TensorYaw yaw, const ImageShape& shape, Rng& rng) {
  switch (yaw) {
    case TensorYaw::kColumnRoll:
      return static_cast<int>(rng.uniform_index(static_cast<std::uint64_t>(shape.width)));
    case TensorYaw::kQuarterTurn:
      return static_cast<int>(rng.uniform_index(4));
    case TensorYaw::kNone:
      return 0;
  }
  return 0;
}

void turn_image(const float* in, const ImageShape& shape, TensorYaw yaw, int turn, float* out) {
  const std::size_t H = static_cast<std::size_t>(shape.height);
  const std::size_t W = static_cast<std::size_t>(shape.width);
  const std::size_t plane = H * W;
  if (yaw == TensorYaw::kNone || plane == 0) {
    std::copy(in, in + shape.elements(), out);
    return;
  }
  if (yaw == TensorYaw::kColumnRoll) {
    const auto w = static_cast<long long>(W);
    const auto s = static_cast<std::size_t>(((turn % w) + w) % w);
    for (std::size_t row = 0; row < static_cast<std::size_t>(shape.channels) * H; ++row) {
      const float* from = in + row * W;
      float* to = out + row * W;
      std::copy(from, from + (W - s), to + s);
      std::copy(from + (W - s), from + W, to);
    }
    return;
  }
  LIDARPR_CHECK(H == W, "a quarter turn needs a square image, got {}x{}", H, W);
  const int quarters = ((turn % 4) + 4) % 4;
  const std::size_t n = W;
  for (int c = 0; c < shape.channels; ++c) {
    const float* from = in + static_cast<std::size_t>(c) * plane;
    float* to = out + static_cast<std::size_t>(c) * plane;
    for (std::size_t y = 0; y < n; ++y) {
      for (std::size_t x = 0; x < n; ++x) {
        // Pixel (y, x) after `quarters` counter-clockwise quarter turns.
        const std::size_t row = quarters == 0   ? y
                                : quarters == 1 ? n - 1 - x
                                : quarters == 2 ? n - 1 - y
                                                : x;
        const std::size_t column = quarters == 0   ? x
                                   : quarters == 1 ? y
                                   : quarters == 2 ? n - 1 - x
                                                   : n - 1 - y;
        to[row * n + column] = from[y * n + x];
      }
    }
  }
}

}  // namespace lidarpr::train
