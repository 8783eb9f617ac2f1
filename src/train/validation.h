#pragma once
/// \file
/// Validation split and Recall@1 of the trainer: the last part of the training frames are
/// queries against the rest (never a test sequence; the paper's code chose its best
/// checkpoint on the test sequences, paper-protocol.md defect 5). Exact brute-force
/// search: a validation set is a few hundred frames. Torch-free.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/matrix_view.h"
#include "data/ground_truth.h"
#include "train/mining.h"
#include "train/train_config.h"

namespace lidarpr::train {

/// Frames [0, pool) train; frames [pool, total) validate.
struct TrainSplit {
  std::size_t pool = 0;
  std::size_t total = 0;
  std::size_t validation() const { return total - pool; }
};

/// Holds out the last round(fraction * total) frames (none when fraction is 0).
TrainSplit split_frames(std::size_t total, double fraction);

/// Which database rows each validation query may retrieve, and which of those are true
/// positives (pose distance < tau).
struct ValidationTargets {
  std::vector<std::vector<std::size_t>>
      candidates_excluded;                          ///< per query: excluded rows, ascending
  std::vector<std::vector<std::size_t>> positives;  ///< per query: positive rows
  std::size_t with_positive() const;
};

/// Targets of `queries` against `database`: a database row is excluded when its frame id
/// is within `exclude_frames` of the query's; a positive is a non-excluded row closer than
/// `tau_m` (2-D when `planar`).
ValidationTargets validation_targets(const data::FrameSet& queries, const data::FrameSet& database,
                                     double tau_m, bool planar, int exclude_frames);

/// Recall@1 in [0, 1] over the queries that have a positive: the share whose nearest
/// allowed database descriptor (L2) is a positive. Returns -1 when no query has one.
double recall_at_1(const MatrixView& queries, const MatrixView& database,
                   const ValidationTargets& targets);

}  // namespace lidarpr::train
