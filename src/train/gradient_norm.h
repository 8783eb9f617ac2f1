#pragma once
/// \file
/// The squared norm of a step's gradients, kept on the device: the trainer and the
/// pretrainer copy it to the host with the step's loss and stop before the optimiser when
/// either is not finite, so a diverged step never reaches the weights.

#include <ATen/core/Tensor.h>

#include <vector>

namespace lidarpr::train {

/// Sum over `parameters` with a gradient of the squared gradient values: a [] float64
/// tensor on the device of `options` (0 when no parameter has a gradient). NaN or infinite
/// when any gradient value is.
at::Tensor squared_gradient_norm(const std::vector<at::Tensor>& parameters,
                                 const at::TensorOptions& options);

}  // namespace lidarpr::train
