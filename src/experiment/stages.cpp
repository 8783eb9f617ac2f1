#include "experiment/stages.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "core/error.h"
#include "core/logging.h"
#include "data/open_sequence.h"
#include "describe/describe_settings.h"
#include "distributed/process_group.h"
#include "eval/report.h"
#include "experiment/run_folder.h"
#include "experiment/training_data.h"
#include "projection/cache_builder.h"
#include "projection/cache_key.h"
#include "projection/sequence_source.h"
#include "projection/types.h"
#include "train/cache_source.h"
#include "train/session_pool.h"
#include "train/stop_signal.h"

namespace lidarpr::experiment {
namespace {

projection::CacheSettings settings_of(const ExperimentConfig& config) {
  return {config.preprocess, config.projection, config.cache};
}

}  // namespace

void require_listed(const ExperimentConfig& config, const std::string& name,
                    const std::string& key) {
  const auto& sequences = config.dataset.sequences;
  if (std::find(sequences.begin(), sequences.end(), name) == sequences.end()) {
    fail("{}: '{}' is not one of dataset.sequences [{}]", key, name, fmt::join(sequences, ", "));
  }
}

void build_caches(const ExperimentConfig& config, const std::vector<std::string>& sequences) {
  const auto settings = settings_of(config);
  for (const auto& name : sequences) {
    const auto sequence = data::open_sequence(config.dataset, name);
    const auto source = projection::frame_source(*sequence);
    const auto report = projection::build_cache(source, settings, config.output.progress);
    fmt::print("{}: {} frames, {} computed, {} reused, {:.1f} s ({:.1f} scans/s)\n", sequence->id(),
               report.frames, report.computed, report.reused, report.seconds,
               report.seconds > 0 ? static_cast<double>(report.computed) / report.seconds : 0.0);
    for (std::size_t k = 0; k < report.files.size(); ++k) {
      fmt::print("  {}\n", report.files[k].string());
      if (!report.blank_frames[k].empty()) {
        spdlog::warn("{} {}: {}; check preprocess.roi and the scans ({})", sequence->id(),
                     report.files[k].filename().string(),
                     projection::describe_blank_frames(report.blank_frames[k], source.frame_ids,
                                                       report.frames),
                     config.train.data.blank_frames == train::BlankFrames::kRefuse
                         ? "training refuses them; train.data.blank_frames: skip leaves them out"
                         : "training leaves them out, train.data.blank_frames: skip");
      }
    }
  }
}

std::vector<CacheCheck> verify_caches(const ExperimentConfig& config,
                                      const std::vector<std::string>& sequences) {
  const auto settings = settings_of(config);
  std::vector<CacheCheck> checks;
  for (const auto& name : sequences) {
    const auto sequence = data::open_sequence(config.dataset, name);
    const auto source = projection::frame_source(*sequence);
    for (auto& status : projection::verify_cache(source, settings)) {
      checks.push_back({sequence->id(), std::move(status), source.frame_ids});
    }
  }
  return checks;
}

// Opens the training sequences (and the validation session, appended last), their first
// train.data.frames frames and their cached tensors, then trains into `run_dir`.
train::TrainSummary train_into(const ExperimentConfig& config, const std::filesystem::path& run_dir,
                               bool resume, distributed::ProcessGroup* group) {
  const auto& data_config = config.train.data;
  const auto& validation_sequence = config.train.validation.sequence;
  // Every name is checked before any sequence is opened: a typo is reported as such.
  for (const auto& name : data_config.sequences)
    require_listed(config, name, "train.data.sequences");
  if (!validation_sequence.empty())
    require_listed(config, validation_sequence, "train.validation.sequence");
  std::vector<OpenedSequence> opened;
  for (const auto& name : data_config.sequences) {
    opened.push_back(open_for_training(config, name, data_config.frames, data_config.projection));
    spdlog::info(
        "training on {} frames of {} ({} projection, rotation {})", opened.back().frames.size(),
        name, data_config.projection,
        opened.back().source->rotates_in_cache() ? "from the cached tensors" : "by re-projection");
  }
  std::size_t validation_frames = 0;
  if (!validation_sequence.empty()) {
    // All of the validation session's frames: it is not trained on, so train.data.frames
    // (a training budget) does not apply to it.
    opened.push_back(open_for_training(config, validation_sequence, 0, data_config.projection));
    validation_frames = opened.back().frames.size();
  }
  std::vector<data::FrameSet> frame_sets;
  std::vector<const train::FrameSource*> sources;
  for (const auto& o : opened) {
    frame_sets.push_back(o.frames);
    sources.push_back(&o.images());
  }
  const train::ConcatFrameSource source(sources);
  // A rank's own device and console settings go to the trainer, not into the config text
  // whose hash the checkpoints carry: every rank resumes the same run.
  train::TrainerSettings settings = training_settings(config);
  settings.input = {
      data_config.projection,
      projection::settings_hash(config.preprocess, config.projection,
                                projection::parse_projection(data_config.projection))};
  if (group != nullptr) {
    settings.model.device = distributed::rank_device(settings.model.device, group->local_rank());
    if (group->rank() > 0) settings.output.progress = ProgressMode::kOff;
  }
  train::Trainer trainer(settings, config::render_experiment(config), run_dir,
                         train::join_sequences(frame_sets, data_config.shared_frame), source,
                         validation_frames, group);
  train::StopOnInterrupt interrupt;
  const train::TrainSummary summary = trainer.run(resume, interrupt.requested());
  if (summary.interrupted) return summary;  // the command says how to continue
  if (group != nullptr && group->rank() > 0) return summary;
  fmt::print(
      "trained {} epochs ({} steps); best validation Recall@1 {}; checkpoints: {} (best), {} "
      "(last)\n",
      summary.epochs_completed, summary.global_step,
      summary.best_recall >= 0
          ? fmt::format("{:.4f} at epoch {}", summary.best_recall, summary.best_epoch + 1)
          : std::string("n/a (validation off)"),
      summary.best_checkpoint.string(), summary.last_checkpoint.string());
  return summary;
}

config::LoadedExperiment load_run_config(const std::filesystem::path& run_dir) {
  const auto config_file = run_dir / "config.yaml";
  if (!std::filesystem::exists(config_file)) {
    fail("--resume {}: not a run folder (no config.yaml in it)", run_dir.string());
  }
  return load(config_file, {});
}

train::TrainSummary resume_training(const std::filesystem::path& run_dir,
                                    distributed::ProcessGroup* group) {
  const auto loaded = load_run_config(run_dir);
  const bool writer = group == nullptr || group->rank() == 0;
  if (writer) attach_log_file(run_dir / "log.txt");
  spdlog::info("resuming run {}", run_dir.string());
  return train_into(loaded.config, run_dir, true, group);
}

void export_banks(describe::BankDescriber& describer, const std::vector<BankTarget>& targets,
                  bool write) {
  for (const auto& target : targets) {
    const auto bank = describer.describe(target.sequence, describe::Purpose::kExport);
    if (!write) continue;
    bank::write_bank(target.dir, bank);
    fmt::print("{}: {} frames, D = {}, {} -> {}\n", target.sequence, bank.size(),
               bank.descriptors.dim, bank.meta.describer, target.dir.string());
  }
}

void share_description(describe::BankDescriber& describer, distributed::ProcessGroup& group) {
  distributed::ProcessGroup* shared = &group;
  describer.share_work({static_cast<std::size_t>(group.rank()),
                        static_cast<std::size_t>(group.size()),
                        [shared](float* values, std::size_t count) {
                          shared->all_reduce_sum(values, count, "gathering descriptors");
                        }});
}

std::filesystem::path evaluate_with_model(const ExperimentConfig& config,
                                          const describe::DescribeOptions& model,
                                          const describe::ModelEvaluationOptions& options,
                                          distributed::ProcessGroup* group) {
  // Model, checkpoint, sequences and their poses are checked before a run folder exists.
  const auto& names = options.sequences.empty() ? config.dataset.sequences : options.sequences;
  const auto targets =
      describe::evaluation_targets(config.eval.regime, names, options.database_sequence);
  // An untrained NetVLAD takes its k-means clusters from the first database, for all banks.
  describe::DescribeOptions describe_options = model;
  if (describe_options.head_init_sequence.empty())
    describe_options.head_init_sequence = targets.front().database;
  const describe::DescribeSettings settings = config::describe_settings(config);
  const auto describer = describe::make_bank_describer(settings, describe_options);
  for (const auto& target : targets) {
    describer->frames_of(target.queries, describe::Purpose::kEvaluation);
    if (target.database != target.queries)
      describer->frames_of(target.database, describe::Purpose::kEvaluation);
  }
  if (group != nullptr) share_description(*describer, *group);
  const bool writer = group == nullptr || group->rank() == 0;
  const auto run_dir = writer ? start_run(config) : std::filesystem::path();
  const auto evaluations = describe::evaluate_model(*describer, settings, options, run_dir, writer);
  for (const auto& evaluation : evaluations) {
    spdlog::info("wrote metrics.json, matches.csv, pr_curve.csv{} to {}",
                 config.eval.plots ? ", pr_curve.png, trajectory.png" : "",
                 evaluation.folder.string());
    fmt::print("{}\n", eval::summary_line(evaluation.result));
  }
  return run_dir;
}

}  // namespace lidarpr::experiment
