#pragma once
/// \file
/// The stages of an experiment as functions: `lidarpr cache build|verify`, `train`,
/// `export` and `eval <config>` call them, and run_experiment (run.h) calls the same ones,
/// so a stage does exactly what its command does. Each prints what its command prints
/// (stdout) and throws lidarpr::Error for user errors.

#include <filesystem>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "config/experiment_config.h"
#include "describe/bank_describer.h"
#include "describe/model_evaluation.h"
#include "describe/sequence_describer.h"
#include "projection/cache_builder.h"
#include "train/trainer.h"

namespace lidarpr::experiment {

/// Fails unless `name` is one of dataset.sequences; `key` names the config key or option
/// that gave it ("run.sequences", "--sequence").
void require_listed(const ExperimentConfig& config, const std::string& name,
                    const std::string& key);

/// `lidarpr cache build`: builds, resumes or repairs the cache files of `sequences` (names
/// of dataset.sequences), one report line per sequence.
void build_caches(const ExperimentConfig& config, const std::vector<std::string>& sequences);

/// One cache file and what checking every record's checksum found.
struct CacheCheck {
  std::string sequence;  ///< The sequence's id
  projection::CacheFileStatus status;
  std::vector<std::string> frame_ids;  ///< The sequence's frame ids (status indexes them)
};

/// `lidarpr cache verify`: every cache file of `sequences`, every record checked.
std::vector<CacheCheck> verify_caches(const ExperimentConfig& config,
                                      const std::vector<std::string>& sequences);

/// `lidarpr train`: trains on train.data into `run_dir` (a run folder holding config.yaml);
/// with `resume`, from its last checkpoint. Prints the summary line (rank 0). With `group`,
/// this process is one rank of a data-parallel run (train::Trainer).
train::TrainSummary train_into(const ExperimentConfig& config, const std::filesystem::path& run_dir,
                               bool resume, distributed::ProcessGroup* group = nullptr);

/// The config stored in run folder `run_dir` (an error naming it when there is none).
config::LoadedExperiment load_run_config(const std::filesystem::path& run_dir);

/// `lidarpr train --resume`: continues the run in `run_dir` with the config stored there.
train::TrainSummary resume_training(const std::filesystem::path& run_dir,
                                    distributed::ProcessGroup* group = nullptr);

/// Where one sequence's bank goes.
struct BankTarget {
  std::string sequence;       ///< A name of dataset.sequences
  std::filesystem::path dir;  ///< The bank folder (replaced when it exists)
};

/// `lidarpr export`: describes each target's sequence and writes its bank, one line each.
/// Without `write` (ranks above 0 of a shared export) it describes and writes nothing.
void export_banks(describe::BankDescriber& describer, const std::vector<BankTarget>& targets,
                  bool write = true);

/// Makes `describer` describe this rank's share of every bank (every size-th batch), the
/// shares summed over `group` into the whole bank on every rank (`lidarpr export`, `lidarpr
/// eval` with several workers).
void share_description(describe::BankDescriber& describer, distributed::ProcessGroup& group);

/// `lidarpr eval <config>` without --bank: checks the model, checkpoint and sequences,
/// creates a run folder, evaluates the model there (describe::evaluate_model, banks reused
/// from options.bank_root when they match) and prints one summary line per evaluation.
/// Returns the run folder. With `group`, the ranks describe the banks in shares and rank 0
/// alone creates the run folder, evaluates and writes (the others return an empty path).
std::filesystem::path evaluate_with_model(const ExperimentConfig& config,
                                          const describe::DescribeOptions& model,
                                          const describe::ModelEvaluationOptions& options,
                                          distributed::ProcessGroup* group = nullptr);

}  // namespace lidarpr::experiment
