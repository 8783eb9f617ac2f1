#pragma once
/// \file
/// InfoNCE (van den Oord et al. 2018; the symmetric form of CLIP) over the pairs of a
/// batch: anchor i's positive is positive i, every other pair's positive a negative,
/// unless marked ambiguous (closer to the anchor than a negative may be), which leaves it
/// out of that row and of that column.

#include <ATen/core/Tensor.h>

namespace lidarpr::train {

struct InfoNceResult {
  at::Tensor loss;        ///< Scalar, with autograd history
  double accuracy = 0.0;  ///< Share of anchors whose most similar candidate is their positive
};

/// anchors, positives: [N, D], L2-normalised; ambiguous: [N, N] bool on the CPU, entry
/// (i, j) true when positive j must not count as a negative of anchor i (the diagonal is
/// ignored). loss = (1/2N) sum_i [ -log softmax_j(s_ij / T)_i - log softmax_j(s_ji / T)_i ]
/// with s = anchors positives^T and the ambiguous entries left out of both softmaxes.
InfoNceResult info_nce(const at::Tensor& anchors, const at::Tensor& positives,
                       const at::Tensor& ambiguous, double temperature);

}  // namespace lidarpr::train
