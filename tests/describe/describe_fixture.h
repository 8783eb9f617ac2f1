#pragma once
// A tiny simulated KITTI dataset (VLP-16, two sessions "00" and "01" of 30 frames, two laps
// each, so the second lap revisits the first) and an ExperimentConfig that describes it
// with the tiny random-init backbone on 64 x 64 BEV tensors. Simulated once per test binary.

#include <filesystem>
#include <memory>
#include <string>

#include "config/experiment_config.h"
#include "support/test_support.h"

namespace lidarpr::describe::testing {

/// The dataset folder (created on first use, removed at exit).
const std::filesystem::path& tiny_dataset();

/// The config over tiny_dataset() with `backbone`, its cache under `work`/cache and its
/// runs under `work`/runs.
ExperimentConfig tiny_experiment(const std::filesystem::path& backbone,
                                 const std::filesystem::path& work);

}  // namespace lidarpr::describe::testing
