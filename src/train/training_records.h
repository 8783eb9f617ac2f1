#pragma once
/// \file
/// What the trainer reports of one optimiser step and of one epoch: the hooks' arguments,
/// the summary's rows and the training log's records. Torch-free.

#include <cstddef>
#include <cstdint>

namespace lidarpr::train {

/// What one optimiser step did, for hooks and logs.
struct StepRecord {
  int epoch = 0;
  std::int64_t global_step = 0;   ///< 1-based count of optimiser steps
  std::size_t step_in_epoch = 0;  ///< 1-based within the epoch
  std::size_t steps_in_epoch = 0;
  double loss = 0.0;  ///< Mean triplet loss of the step's tuples
  std::size_t tuples = 0;
  std::size_t violating = 0;  ///< Tuples of the step with a positive loss
  double lr_factor = 1.0;
  double seconds = 0.0;  ///< Wall time of the step (data wait included)
};

/// What one epoch did.
struct EpochRecord {
  int epoch = 0;
  std::size_t steps = 0;
  double loss = 0.0;                    ///< Mean over the epoch's tuples
  double violating_share = 0.0;         ///< Tuples with a positive loss / tuples
  double mined_violating_share = -1.0;  ///< Of the tuples mined at this epoch's start (-1: none)
  double recall_at_1 = -1.0;            ///< Validation Recall@1 after the epoch (-1: not validated)
  double data_wait_share = 0.0;         ///< Time the model waited for batches / epoch time
  double tuples_per_second = 0.0;
  double seconds = 0.0;
};

}  // namespace lidarpr::train
