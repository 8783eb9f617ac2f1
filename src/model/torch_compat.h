#pragma once
/// \file
/// Every LibTorch version difference lidarpr meets, in one header: Debian's 1.13 (CI, the
/// CPU machines) and the official 2.x builds users take for CUDA. Header-only; included by
/// the model, the trainer and the distributed module. Compiled against 1.13 here; the 2.x
/// branches follow the 2.x headers and have not been compiled yet (issue 18's GPU check
/// builds them).

#include <ATen/autocast_mode.h>
#include <torch/version.h>

/// True for LibTorch major.minor or newer.
#define LIDARPR_TORCH_AT_LEAST(major, minor) \
  (TORCH_VERSION_MAJOR > (major) ||          \
   (TORCH_VERSION_MAJOR == (major) && TORCH_VERSION_MINOR >= (minor)))

namespace lidarpr::torch_compat {

/// Switches CUDA autocast for the calling thread. Up to 2.3 the call was CUDA-only and took
/// no device; 2.4 (PyTorch PR #124359) made it per device and deprecated the old form.
inline void set_cuda_autocast(bool enabled) {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  at::autocast::set_autocast_enabled(at::kCUDA, enabled);
#else
  at::autocast::set_enabled(enabled);
#endif
}

/// The reduced precision CUDA autocast casts to (same version split).
inline void set_cuda_autocast_dtype(at::ScalarType dtype) {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  at::autocast::set_autocast_dtype(at::kCUDA, dtype);
#else
  at::autocast::set_autocast_gpu_dtype(dtype);
#endif
}

/// The reduced precision of CUDA autocast (same version split).
inline at::ScalarType cuda_autocast_dtype() {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  return at::autocast::get_autocast_dtype(at::kCUDA);
#else
  return at::autocast::get_autocast_gpu_dtype();
#endif
}

/// Whether CUDA autocast is on for the calling thread (same version split).
inline bool cuda_autocast_enabled() {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  return at::autocast::is_autocast_enabled(at::kCUDA);
#else
  return at::autocast::is_enabled();
#endif
}

/// Switches CPU autocast for the calling thread (model.precision bf16 on the CPU); same
/// version split as set_cuda_autocast.
inline void set_cpu_autocast(bool enabled) {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  at::autocast::set_autocast_enabled(at::kCPU, enabled);
#else
  at::autocast::set_cpu_enabled(enabled);
#endif
}

/// The reduced precision CPU autocast casts to.
inline void set_cpu_autocast_dtype(at::ScalarType dtype) {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  at::autocast::set_autocast_dtype(at::kCPU, dtype);
#else
  at::autocast::set_autocast_cpu_dtype(dtype);
#endif
}

inline at::ScalarType cpu_autocast_dtype() {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  return at::autocast::get_autocast_dtype(at::kCPU);
#else
  return at::autocast::get_autocast_cpu_dtype();
#endif
}

inline bool cpu_autocast_enabled() {
#if LIDARPR_TORCH_AT_LEAST(2, 4)
  return at::autocast::is_autocast_enabled(at::kCPU);
#else
  return at::autocast::is_cpu_enabled();
#endif
}

}  // namespace lidarpr::torch_compat
