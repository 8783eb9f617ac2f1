#include "train/info_nce.h"

#include <torch/torch.h>

#include <limits>

#include "core/error.h"

namespace lidarpr::train {

InfoNceResult info_nce(const at::Tensor& anchors, const at::Tensor& positives,
                       const at::Tensor& ambiguous, double temperature) {
  const std::int64_t n = anchors.size(0);
  LIDARPR_CHECK(positives.size(0) == n && ambiguous.size(0) == n && ambiguous.size(1) == n,
                "info_nce: {} anchors, {} positives, ambiguous {}x{}", n, positives.size(0),
                ambiguous.size(0), ambiguous.size(1));
  const auto off_diagonal =
      ambiguous.to(torch::kBool).logical_and(torch::eye(n, torch::kBool).logical_not());
  const auto logits =
      (torch::matmul(anchors, positives.t()) / temperature)
          .masked_fill(off_diagonal.to(anchors.device()), -std::numeric_limits<float>::infinity());
  const auto target =
      torch::arange(n, torch::TensorOptions().dtype(torch::kLong).device(logits.device()));
  InfoNceResult result;
  result.loss = 0.5 * (torch::nn::functional::cross_entropy(logits, target) +
                       torch::nn::functional::cross_entropy(logits.t(), target));
  result.accuracy = logits.detach().argmax(1).eq(target).to(torch::kFloat32).mean().item<double>();
  return result;
}

}  // namespace lidarpr::train
