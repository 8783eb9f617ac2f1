#pragma once
/// \file
/// Triplet loss with margin on L2-normalised descriptors (the paper's training loss;
/// its released code used InfoNCE instead, paper-protocol.md defect 6).

#include <ATen/core/Tensor.h>

#include "train/train_config.h"

namespace lidarpr::train {

/// descriptors: [T, 2 + K, D] float32 (anchor, positive, K negatives per tuple), not
/// necessarily normalised (they are L2-normalised here). Returns the per-tuple loss [T]:
/// sum (or mean) over k of max(0, d(a, p) - d(a, n_k) + margin), d Euclidean.
at::Tensor triplet_loss(const at::Tensor& descriptors, const LossConfig& config);

}  // namespace lidarpr::train
