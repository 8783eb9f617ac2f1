#pragma once
/// \file
/// When a stage of an experiment (run_experiment, `lidarpr run`) is up to date. Each rule looks at
/// the stage's real outputs and at the config keys that shape them, never at time stamps:
///
/// - cache: every cache file of dataset.sequences exists and every record passes its
///   checksum (verify_caches). The file name holds the key of its settings, so other
///   preprocess/projection settings mean other files.
/// - train: a run folder <output.root>/<experiment>/<time>/ whose config.yaml has the same
///   training inputs (kTrainKeys) and whose `last` checkpoint finished train.epochs, with
///   state.json's config hash matching that config.yaml. Its `best` checkpoint feeds export
///   and eval. A matching run that stopped early is resumed instead of started anew.
/// - export: <store>/export_inputs.json records, per sequence, the fingerprint of the
///   bank's inputs (kExportKeys, the checkpoint's and the backbone's file checksums, the
///   k-means sequence of an untrained NetVLAD) and the checksums of the bank's files; a
///   sequence is up to date when both still match.
/// - eval: a run folder of the experiment whose eval_inputs.json holds the fingerprint of
///   the eval section, the evaluated sequences and the checksums of their banks, and whose
///   metrics.json files exist.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment_config.h"

namespace lidarpr::experiment {

/// Config keys whose values shape each stage's output (see config::render_keys).
extern const std::vector<std::string> kTrainKeys;
extern const std::vector<std::string> kExportKeys;
extern const std::vector<std::string> kEvalKeys;

/// A stage's outputs and whether they can stand as they are.
struct StageStatus {
  bool up_to_date = false;
  std::string why;  ///< "12 cache files verified", "no bank for 02", ...
};

/// A training run of the experiment with the config's training inputs.
struct TrainRun {
  std::filesystem::path dir;
  bool finished = false;
  std::filesystem::path
      best;  ///< Checkpoint folder `best` (else `last`) points at; empty when none
};

StageStatus cache_status(const ExperimentConfig& config);

/// The newest finished run with the training inputs of `config`, else the newest unfinished
/// one that has a checkpoint to resume from; nothing when neither exists.
std::optional<TrainRun> find_train_run(const ExperimentConfig& config);

/// The sequences the export and eval stages describe (run.sequences, else dataset.sequences).
std::vector<std::string> stage_sequences(const ExperimentConfig& config);

/// The export stage's bank store (run.banks, else <output.root>/<experiment>/banks).
std::filesystem::path bank_store(const ExperimentConfig& config);

/// What the export stage's banks are made from: kExportKeys, the checksums of the
/// checkpoint's model.pt (`checkpoint` is a checkpoint folder; empty = the untrained model)
/// and of the backbone file, and the k-means sequence of an untrained NetVLAD.
std::string export_inputs(const ExperimentConfig& config, const std::filesystem::path& checkpoint);

/// Fingerprint of `sequence`'s bank made from `inputs` (export_inputs).
std::string bank_fingerprint(const std::string& inputs, const std::string& sequence);

/// The sequences of stage_sequences() whose bank in the store is missing or stale, and why.
struct ExportStatus {
  std::vector<std::string> stale;
  std::string why;  ///< Of the first stale sequence, or what is up to date
};
ExportStatus export_status(const ExperimentConfig& config, const std::string& inputs);

/// Records in the store that `sequence`'s bank (just written) was made with `fingerprint`.
void record_bank(const ExperimentConfig& config, const std::string& sequence,
                 const std::string& fingerprint);

/// Fingerprint of the eval stage's inputs: kEvalKeys, the sequences, their banks' files.
/// Call when every bank exists (after the export stage).
std::string eval_fingerprint(const ExperimentConfig& config);

/// The newest run folder of the experiment holding an evaluation with `fingerprint`.
StageStatus eval_status(const ExperimentConfig& config, const std::string& fingerprint);

/// Marks `run_dir` as the evaluation of `fingerprint` (written last, so its presence means
/// the evaluation finished).
void record_evaluation(const std::filesystem::path& run_dir, const std::string& fingerprint);

}  // namespace lidarpr::experiment
