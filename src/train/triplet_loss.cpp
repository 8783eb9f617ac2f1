#include "train/triplet_loss.h"

#include <torch/torch.h>

#include "core/error.h"

namespace lidarpr::train {

namespace {

/// Euclidean distance over the last dimension; the epsilon keeps the gradient finite
/// when two descriptors coincide (an anchor and its unrotated positive can).
at::Tensor distance(const at::Tensor& a, const at::Tensor& b) {
  return torch::sqrt((a - b).pow(2).sum(-1) + 1e-12);
}

}  // namespace

at::Tensor triplet_loss(const at::Tensor& descriptors, const LossConfig& config) {
  if (descriptors.dim() != 3 || descriptors.size(1) < 3) {
    fail("triplet loss expects descriptors [T, 2 + K, D] with K >= 1, got {}",
         fmt::format("{}", fmt::join(descriptors.sizes(), ", ")));
  }
  const auto unit = torch::nn::functional::normalize(
      descriptors.to(torch::kFloat32),
      torch::nn::functional::NormalizeFuncOptions().dim(-1).eps(1e-12));
  const auto anchor = unit.select(1, 0);                        // [T, D]
  const auto positive = unit.select(1, 1);                      // [T, D]
  const auto negatives = unit.slice(1, 2);                      // [T, K, D]
  const auto d_pos = distance(anchor, positive);                // [T]
  const auto d_neg = distance(anchor.unsqueeze(1), negatives);  // [T, K]
  const auto terms = torch::relu(d_pos.unsqueeze(1) - d_neg + config.margin);
  return config.reduction == LossReduction::kSum ? terms.sum(1) : terms.mean(1);
}

}  // namespace lidarpr::train
