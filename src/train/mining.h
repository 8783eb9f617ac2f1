#pragma once
/// \file
/// Hard-negative mining on a descriptor bank of the training pool (NetVLAD, Arandjelovic
/// et al. 2016; the paper rebuilds the bank at epoch 0 and every 2nd epoch): per anchor,
/// the negatives nearest in descriptor space among frames beyond the negative threshold
/// (or, semi-hard, the nearest of those farther than the positive),
/// optionally mixed with random ones, and a random or nearest true positive. Torch-free.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/matrix_view.h"
#include "core/rng.h"
#include "train/train_config.h"
#include "train/tuples.h"

namespace lidarpr::train {

/// Euclidean distance between two rows of dimension `dim`.
double descriptor_distance(const float* a, const float* b, std::size_t dim);

/// Tuples mined at one epoch: tuples[i] belongs to sampler.anchors()[i].
struct MiningState {
  int epoch = -1;  ///< Epoch whose bank they come from; -1 = never mined
  std::vector<Tuple> tuples;
  std::size_t violating = 0;  ///< Mined tuples with d(a,p) + margin > d(a, nearest negative)
  bool empty() const { return epoch < 0; }
};

/// Mines one tuple per anchor of `sampler` from `bank` (rows = sampler.pool_size()).
/// Randomness (random positives, random share of negatives) comes from `rng.derive(anchor)`,
/// so the result does not depend on the thread count. Distances are computed in blocks of
/// anchors (BLAS-style, bounded memory) and the per-anchor selection runs in parallel.
MiningState mine_tuples(const TupleSampler& sampler, const MatrixView& bank,
                        const MiningConfig& config, double margin, int epoch, const Rng& rng);

/// True when mining is due at the start of `epoch` (first_epoch, then every `every`).
bool mining_due(const MiningConfig& config, int epoch);

/// Triplet-margin violations of `tuple` in `bank`: whether d(a,p) + margin > d(a,n) for
/// its hardest negative.
bool violates_margin(const Tuple& tuple, const MatrixView& bank, double margin);

}  // namespace lidarpr::train
