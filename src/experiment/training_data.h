#pragma once
/// \file
/// A sequence's frames and cached projection tensors, opened for training: what `lidarpr
/// train` and `lidarpr pretrain` read. Blank frames are refused or left out as
/// train.data.blank_frames says.

#include <cstdint>
#include <memory>
#include <string>

#include "config/experiment_config.h"
#include "data/ground_truth.h"
#include "data/sequence.h"
#include "train/cache_source.h"
#include "train/session_pool.h"

namespace lidarpr::experiment {

/// One sequence's frames and cached tensors for training or validation.
struct OpenedSequence {
  std::unique_ptr<data::Sequence> sequence;
  data::FrameSet frames;
  std::unique_ptr<train::CacheFrameSource> source;
  /// The frames of `source` that training uses, when blank ones are left out.
  std::unique_ptr<train::SubsetFrameSource> kept;

  const train::FrameSource& images() const {
    return kept ? static_cast<const train::FrameSource&>(*kept) : *source;
  }
};

/// Opens sequence `name`, keeps its first `frames` frames (0 = all) and opens their tensors
/// of `projection` (bev, polar, range, front) in the cache. Throws lidarpr::Error naming
/// the sequence for a missing cache, too few frames, or blank frames that
/// train.data.blank_frames refuses.
OpenedSequence open_for_training(const ExperimentConfig& config, const std::string& name,
                                 std::int64_t frames, const std::string& projection);

}  // namespace lidarpr::experiment
