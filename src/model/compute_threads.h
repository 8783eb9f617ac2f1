#pragma once
/// \file
/// How many cores the model's arithmetic runs on (model.threads), across the two thread
/// pools LibTorch's kernels use. torch::set_num_threads sizes LibTorch's intra-op pool
/// (OpenMP: ATen's own kernels, oneDNN's and MKL's), but a LibTorch built on OpenBLAS
/// (Debian's) multiplies float32 matrices in OpenBLAS's own pthreads pool, which stays at
/// every core: a "one thread" float32 describe then runs on two. And the two pools must not
/// both be multi-threaded: OpenMP's idle workers spin while OpenBLAS's work, and a ViT-S/16
/// describe on two cores with both pools at two takes 2.5x as long as on one core
/// (docs/benchmarks.md, "Reduced precision").

#include "model/model_config.h"

namespace lidarpr::model {

/// Sizes both pools for `threads` (>= 1) cores, for the whole process: the pool that runs
/// `precision`'s matrix products gets them, the other one thread. float32 on an OpenBLAS
/// LibTorch multiplies in OpenBLAS (intra-op 1, OpenBLAS `threads`); bf16, int8, and every
/// precision on a LibTorch without OpenBLAS (MKL) multiply in oneDNN or MKL inside the
/// intra-op pool (intra-op `threads`, OpenBLAS 1).
void set_compute_threads(int threads, Precision precision);

/// Threads of OpenBLAS's pool, or 0 when this LibTorch does not use OpenBLAS.
int openblas_threads();

}  // namespace lidarpr::model
