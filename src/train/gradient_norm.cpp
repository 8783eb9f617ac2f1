#include "train/gradient_norm.h"

#include <torch/torch.h>

namespace lidarpr::train {

at::Tensor squared_gradient_norm(const std::vector<at::Tensor>& parameters,
                                 const at::TensorOptions& options) {
  at::Tensor sum = torch::zeros({}, options.dtype(torch::kFloat64));
  for (const auto& parameter : parameters) {
    const at::Tensor& gradient = parameter.grad();
    if (!gradient.defined()) continue;
    sum += gradient.detach().square().sum(torch::kFloat64).to(sum.device());
  }
  return sum;
}

}  // namespace lidarpr::train
