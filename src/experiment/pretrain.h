#pragma once
/// \file
/// `lidarpr pretrain <config>`: a backbone whose every weight is trained on other worlds
/// (section `pretrain`), written as a TorchScript file that loads like DINOv3's. Simulates
/// the worlds (pretrain.simulate), builds their caches, trains (train::Pretrainer) and
/// writes pretrain.output atomically with what made it in its attributes. Skips it all
/// when pretrain.output already records the same inputs.

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "config/experiment_config.h"
#include "train/pretrainer.h"

namespace lidarpr::experiment {

struct PretrainOutcome {
  bool up_to_date = false;   ///< pretrain.output had these inputs: nothing was done
  bool interrupted = false;  ///< Stopped by `stop`: nothing was written
  std::filesystem::path backbone;
  std::string identity;           ///< hex64 of the inputs (pretrain_identity)
  std::filesystem::path run_dir;  ///< The run folder (empty when up to date)
  train::PretrainSummary summary;
};

/// The command. pretrain.output's identity (`pretrain_identity`, 16 hex digits) changes
/// whenever the backbone pretraining would write could change: the seed, model.head and
/// model.input_channels, the pretrain keys but its output path, the starting backbone's
/// checksum, and per world its seed and the keys that make its data and tuples (dataset,
/// simulation, preprocess, projection, cache.dtype, train.tuples, train.data.shared_frame,
/// train.data.blank_frames). Throws lidarpr::Error naming a world config that does not
/// load, or a missing model.backbone.
/// `overrides` (the command line's --set) apply to every world config too, so
/// one override changes the worlds' sensor or images as it changes the config's. With
/// `force`, pretrains even when pretrain.output is up to date.
PretrainOutcome pretrain_backbone(const ExperimentConfig& config,
                                  const std::vector<std::string>& overrides, bool force,
                                  const std::atomic<bool>& stop);

}  // namespace lidarpr::experiment
