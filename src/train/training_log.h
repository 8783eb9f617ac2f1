#pragma once
/// \file
/// The logs of a training run, fed by named records (training_records.h): steps.csv and
/// epochs.csv in the run folder (read back when a run resumes), TensorBoard events
/// (tensorboard/) and curves.png. Every rank keeps the tables (a resumed epoch's totals
/// come from them); only the writing rank (rank 0, or the only process) opens the event
/// file and writes. Torch-free.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>

#include "train/scalar_table.h"
#include "train/training_records.h"

namespace lidarpr::train {

class EventWriter;

/// Sums over the steps of one epoch that are in the log.
struct EpochTotals {
  double loss_sum = 0.0;  ///< Sum over steps of loss x tuples
  double tuples = 0.0;
  double violating = 0.0;
};

class TrainingLog {
 public:
  /// Empty tables for a run in `run_dir`; `writer`: this rank writes the files.
  TrainingLog(std::filesystem::path run_dir, bool writer);
  ~TrainingLog();
  TrainingLog(TrainingLog&&) noexcept;
  TrainingLog& operator=(TrainingLog&&) noexcept;

  /// Reads steps.csv and epochs.csv back, without the steps after `global_step` and the
  /// epochs from `epochs_done` on (logged after the checkpoint a run resumes from). Throws
  /// lidarpr::Error naming the file for a malformed one; a missing one is empty.
  void resume(std::int64_t global_step, int epochs_done);
  /// The writer opens its TensorBoard event file (run_dir/tensorboard/); others do nothing.
  void open_events();

  /// One optimiser step, with the learning rates it used (lr_lora 0 without LoRA).
  void add_step(const StepRecord& step, double lr_lora, double lr_head);
  /// One finished epoch after `global_step` steps in all; `all_reduce_share` only for a
  /// data-parallel run.
  void add_epoch(const EpochRecord& epoch, std::int64_t global_step,
                 std::optional<double> all_reduce_share);

  /// The totals of the steps logged for `epoch` (0-based).
  EpochTotals totals(int epoch) const;
  /// The writer writes steps.csv, epochs.csv and curves.png (atomically); others nothing.
  void write() const;

 private:
  void scalar(const char* tag, std::int64_t step, double value);

  std::filesystem::path run_dir_;
  bool writer_ = false;
  ScalarTable steps_;
  ScalarTable epochs_;
  std::unique_ptr<EventWriter> events_;
};

}  // namespace lidarpr::train
