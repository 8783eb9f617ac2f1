#pragma once
/// \file
/// CUDA mixed precision for one scope, shared by inference
/// (PlaceModel::describe) and the training forward. Only CUDA autocast is switched: CPU
/// autocast to bfloat16 would change the numbers the CPU determinism tests rely on.

#include <ATen/autocast_mode.h>

#include "model/torch_compat.h"

namespace lidarpr::model {

class AutocastScope {
 public:
  explicit AutocastScope(bool enable) : enabled_(enable) {
    if (enabled_) torch_compat::set_cuda_autocast(true);
  }
  ~AutocastScope() {
    if (enabled_) {
      at::autocast::clear_cache();
      torch_compat::set_cuda_autocast(false);
    }
  }
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool enabled_;
};

}  // namespace lidarpr::model
