#pragma once
/// \file
/// The training loop of `lidarpr train`: pose-aware tuples from the training frames,
/// hard-negative mining every N epochs, AdamW with a LoRA group and a head group, triplet
/// loss, validation Recall@1 on the held-out frames, checkpoints (`last` every epoch and
/// on interrupt, `best` on validation) and logs (steps.csv, epochs.csv, TensorBoard events,
/// curves.png, progress bar) in the run folder.
///
/// The trainer holds no global state: everything lives in the Trainer object (model,
/// optimiser, generators, loader), and the stop request comes in as a flag, so several
/// trainers (one per rank of a data-parallel run) can live in one process.
/// Torch stays behind the pimpl: this header is torch-free.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "data/ground_truth.h"
#include "train/frame_source.h"
#include "train/train_config.h"
#include "train/training_records.h"

namespace lidarpr::distributed {
class ProcessGroup;
}

namespace lidarpr::train {

struct TrainSummary {
  bool interrupted = false;
  int epochs_completed = 0;
  std::int64_t global_step = 0;
  std::vector<StepRecord> steps;    ///< Steps run in this call
  std::vector<EpochRecord> epochs;  ///< Epochs finished in this call
  double best_recall = -1.0;
  int best_epoch = -1;
  std::filesystem::path last_checkpoint;
  std::filesystem::path best_checkpoint;
};

struct TrainHooks {
  /// Called after every optimiser step (before an interrupt is honoured).
  std::function<void(const StepRecord&)> after_step;
};

class Trainer {
 public:
  /// `frames` are the training frames (poses, times, ids) in the order of `source`, which
  /// must outlive the trainer. With `validation_session_frames` = 0, the last
  /// train.validation.fraction of them are held out; otherwise the last
  /// `validation_session_frames` are a validation session (train.validation.sequence),
  /// queried against all the others, and never trained on. `config_text` is the resolved
  /// config (its hash goes into checkpoints). Throws lidarpr::Error for bad settings (no
  /// tuples, thresholds, a source that disagrees with the model's input channels).
  ///
  /// With `group` (data-parallel training; it must outlive the trainer), every rank
  /// builds the same trainer: the parameters are broadcast from rank 0, each step's tuples
  /// are split across the ranks and the gradients summed, so the ranks stay identical and
  /// equal one process with the same train.batch_tuples. Mining and validation banks are
  /// described in shares and summed; rank 0 alone writes checkpoints and logs.
  Trainer(const TrainerSettings& config, std::string config_text, std::filesystem::path run_dir,
          data::FrameSet frames, const FrameSource& source,
          std::size_t validation_session_frames = 0, distributed::ProcessGroup* group = nullptr);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// Trains until train.epochs or until `stop` turns true (then the current step ends, a
  /// checkpoint is saved and the summary says interrupted). With `resume`, continues from
  /// run_dir/checkpoints/last (an error when there is none, or when it was written with
  /// another config); without, an existing checkpoint is an error.
  TrainSummary run(bool resume, const std::atomic<bool>& stop, const TrainHooks& hooks = {});

  /// Validation Recall@1 of the current model (-1 when validation is off).
  double validate();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// hex64 of checksum64(config_text).
std::string config_hash(const std::string& config_text);

}  // namespace lidarpr::train
