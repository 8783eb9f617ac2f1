#pragma once
/// \file
/// Mixed precision for one scope, shared by inference (PlaceModel::describe) and the
/// training forward. CUDA autocast follows model.autocast / train.autocast; CPU autocast is
/// switched only for model.precision bf16, since it changes the numbers the CPU
/// determinism tests rely on.

#include <ATen/autocast_mode.h>
#include <c10/core/DeviceType.h>

#include "model/model_config.h"
#include "model/torch_compat.h"

namespace lidarpr::model {

inline at::ScalarType autocast_scalar_type(AutocastType type) {
  return type == AutocastType::kFloat16 ? at::kHalf : at::kBFloat16;
}

class AutocastScope {
 public:
  /// Autocast to `type` on `device` (CUDA or CPU) while the scope lives, when `enable`.
  AutocastScope(bool enable, AutocastType type, c10::DeviceType device = c10::kCUDA)
      : enabled_(enable), cpu_(device == c10::kCPU) {
    if (!enabled_) return;
    if (cpu_) {
      previous_dtype_ = torch_compat::cpu_autocast_dtype();
      previous_enabled_ = torch_compat::cpu_autocast_enabled();
      torch_compat::set_cpu_autocast_dtype(autocast_scalar_type(type));
      torch_compat::set_cpu_autocast(true);
    } else {
      previous_dtype_ = torch_compat::cuda_autocast_dtype();
      previous_enabled_ = torch_compat::cuda_autocast_enabled();
      torch_compat::set_cuda_autocast_dtype(autocast_scalar_type(type));
      torch_compat::set_cuda_autocast(true);
    }
  }
  ~AutocastScope() {
    if (!enabled_) return;
    at::autocast::clear_cache();
    if (cpu_) {
      torch_compat::set_cpu_autocast(previous_enabled_);
      torch_compat::set_cpu_autocast_dtype(previous_dtype_);
    } else {
      torch_compat::set_cuda_autocast(previous_enabled_);
      torch_compat::set_cuda_autocast_dtype(previous_dtype_);
    }
  }
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool enabled_;
  bool cpu_;
  bool previous_enabled_ = false;
  at::ScalarType previous_dtype_ = at::kHalf;
};

}  // namespace lidarpr::model
