#pragma once
/// \file
/// An experiment's stages (run.stages: cache, train, export, eval) in order, each skipped
/// when its outputs are up to date (up_to_date.h) and each doing what its own command does
/// (stages.h). `lidarpr run` is this function with the options parsed from its command
/// line; a script or a test calls it the same way.

#include <vector>

#include "config/experiment.h"
#include "config/run_config.h"

namespace lidarpr::experiment {

struct RunOptions {
  std::vector<Stage> only;  ///< Run only these stages of run.stages; empty = all of them
  bool force = false;       ///< Run the chosen stages even when they are up to date
  bool dry_run = false;     ///< Only say which stages would run and why
};

/// Prints one line per stage (running, skipped and why, pending in a dry run) and a summary.
/// Throws lidarpr::Error for a stage of `only` not in run.stages, or one left out that a
/// later stage needs and that is not up to date; Interrupted when Ctrl-C stopped training
/// (a checkpoint is saved: running again resumes it).
void run_experiment(const config::LoadedExperiment& loaded, const RunOptions& options);

}  // namespace lidarpr::experiment
