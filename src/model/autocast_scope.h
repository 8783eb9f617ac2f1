#pragma once
/// \file
/// CUDA mixed precision for one scope, shared by inference
/// (PlaceModel::describe) and the training forward. Only CUDA autocast is switched: CPU
/// autocast to bfloat16 would change the numbers the CPU determinism tests rely on.

#include <ATen/autocast_mode.h>

#include "model/model_config.h"
#include "model/torch_compat.h"

namespace lidarpr::model {

inline at::ScalarType autocast_scalar_type(AutocastType type) {
  return type == AutocastType::kFloat16 ? at::kHalf : at::kBFloat16;
}

class AutocastScope {
 public:
  AutocastScope(bool enable, AutocastType type) : enabled_(enable) {
    if (!enabled_) return;
    previous_dtype_ = torch_compat::cuda_autocast_dtype();
    torch_compat::set_cuda_autocast_dtype(autocast_scalar_type(type));
    torch_compat::set_cuda_autocast(true);
  }
  ~AutocastScope() {
    if (enabled_) {
      at::autocast::clear_cache();
      torch_compat::set_cuda_autocast(false);
      torch_compat::set_cuda_autocast_dtype(previous_dtype_);
    }
  }
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool enabled_;
  at::ScalarType previous_dtype_ = at::kHalf;
};

}  // namespace lidarpr::model
