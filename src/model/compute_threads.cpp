#include "model/compute_threads.h"

#include <dlfcn.h>
#include <torch/torch.h>

#include "core/error.h"

namespace lidarpr::model {

namespace {

/// OpenBLAS's C entry `name`, looked up in the process (linked by LibTorch or not at all),
/// so lidarpr does not link OpenBLAS itself.
template <typename Signature>
Signature* openblas_entry(const char* name) {
  return reinterpret_cast<Signature*>(dlsym(RTLD_DEFAULT, name));
}

}  // namespace

void set_compute_threads(int threads, Precision precision) {
  if (threads < 1) fail("model.threads is {}, expected >= 1 (or 0: LibTorch's default)", threads);
  auto* set_openblas = openblas_entry<void(int)>("openblas_set_num_threads");
  const bool products_in_openblas = set_openblas != nullptr && precision == Precision::kFloat32;
  torch::set_num_threads(products_in_openblas ? 1 : threads);
  if (set_openblas != nullptr) set_openblas(products_in_openblas ? threads : 1);
}

int openblas_threads() {
  auto* get = openblas_entry<int()>("openblas_get_num_threads");
  return get ? get() : 0;
}

}  // namespace lidarpr::model
