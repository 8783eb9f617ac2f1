#pragma once
/// \file
/// Loading an experiment's config and creating its run folders, as every front end (the
/// `lidarpr` command, a robot's process, a test) does before a stage writes anything.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "config/experiment_config.h"

namespace lidarpr::experiment {

/// Loads and validates `file` (defaults when absent) with `overrides` (key=value), then
/// applies its `output` settings (log level). Throws lidarpr::Error listing every problem.
config::LoadedExperiment load(const std::optional<std::filesystem::path>& file,
                              const std::vector<std::string>& overrides);

/// Creates <output.root>/<experiment>/<time>/, writes the resolved config.yaml there and
/// starts logging to log.txt in it (appending). Returns the folder.
std::filesystem::path start_run(const ExperimentConfig& config);

}  // namespace lidarpr::experiment
