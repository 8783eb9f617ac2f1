#pragma once
/// \file
/// `lidarpr loop calibrate`: the acceptance threshold picked on a validation session's replay.

#include <filesystem>

#include "config/experiment_config.h"
#include "experiment/loop_replay.h"
#include "recognition/threshold_calibration.h"

namespace lidarpr::experiment {

/// Replays `options.sequence` (a validation session) with every gated candidate accepted and
/// no verification, picks the threshold (loop.calibration) and writes it to
/// recognizer_factory::threshold_file(config) and to `run_dir`/threshold.json (with
/// loops.csv and latency.csv of the replay). Prints what it chose.
recognition::Calibration calibrate_loop(const ExperimentConfig& config,
                                        const LoopReplayOptions& options,
                                        const std::filesystem::path& run_dir);

}  // namespace lidarpr::experiment
