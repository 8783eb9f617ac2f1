// `lidarpr train <config>` and `lidarpr train --resume <run dir>`: fine-tunes the place
// model on projection tensors from the cache (sections `dataset`, `preprocess`,
// `projection`, `cache`, `model`, `train`).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "apps/lidarpr/commands.h"
#include "apps/lidarpr/stages.h"
#include "core/error.h"
#include "core/logging.h"
#include "data/open_sequence.h"
#include "projection/cache_builder.h"
#include "projection/sequence_source.h"
#include "projection/types.h"
#include "train/cache_source.h"
#include "train/session_pool.h"
#include "train/stop_signal.h"
#include "train/trainer.h"

namespace lidarpr::app {
namespace {

struct TrainOptions {
  std::string resume;
};

/// One sequence's frames and cached tensors for training or validation.
struct OpenedSequence {
  std::unique_ptr<data::Sequence> sequence;
  data::FrameSet frames;
  std::unique_ptr<train::CacheFrameSource> source;
};

/// Fails unless `name` is one of dataset.sequences; `key` names the config key that gave it.
void require_listed(const ExperimentConfig& config, const std::string& name,
                    const std::string& key) {
  const auto& sequences = config.dataset.sequences;
  if (std::find(sequences.begin(), sequences.end(), name) == sequences.end()) {
    fail("{}: '{}' is not one of dataset.sequences [{}]", key, name, fmt::join(sequences, ", "));
  }
}

/// Opens sequence `name`, keeps its first `frames` frames (0 = all) and opens their tensors
/// of train.data.projection in the cache.
OpenedSequence open_for_training(const ExperimentConfig& config, const std::string& name,
                                 std::int64_t frames) {
  OpenedSequence opened;
  opened.sequence = data::open_sequence(config.dataset, name);
  opened.sequence->require_poses("training (positives and negatives come from the poses)");
  std::size_t count = opened.sequence->size();
  if (frames > 0) {
    if (static_cast<std::size_t>(frames) > count) {
      fail("train.data.frames = {} but sequence {} has {} frames (after dataset.selection)", frames,
           opened.sequence->id(), count);
    }
    count = static_cast<std::size_t>(frames);
  }
  opened.frames = data::frame_set_of(*opened.sequence);
  opened.frames.positions.resize(count);
  opened.frames.times.resize(count);
  opened.frames.frame_ids.resize(count);

  const auto& projection_name = config.train.data.projection;
  const auto kind = projection::parse_projection(projection_name);
  const projection::CacheSettings settings{config.preprocess, config.projection, config.cache};
  auto cache = with_context(fmt::format("opening the {} cache of {} for train.data.projection "
                                        "(build it with `lidarpr cache build`)",
                                        projection_name, opened.sequence->id()),
                            [&] {
                              return projection::open_cache(
                                  projection::frame_source(*opened.sequence), settings, kind);
                            });
  const auto blank = cache.blank_frames(count);
  if (!blank.empty()) {
    fail(
        "cannot train on sequence {} ({} cache {}): {}; a blank image teaches nothing and makes "
        "every tuple with it ambiguous: fix preprocess.roi or the scans, or leave those frames "
        "out with dataset.selection (`lidarpr cache verify` lists them)",
        opened.sequence->id(), projection_name, cache.path().string(),
        projection::describe_blank_frames(blank, cache.frame_ids(), count));
  }
  opened.source = std::make_unique<train::CacheFrameSource>(std::move(cache), kind, settings,
                                                            *opened.sequence, count);
  return opened;
}

/// An interrupted run saved a checkpoint: exit 130 (through main) with the command that
/// continues it, so that a script can tell it from a finished run.
void stop_if_interrupted(const train::TrainSummary& summary, const std::filesystem::path& run_dir) {
  if (!summary.interrupted) return;
  throw Interrupted(
      fmt::format("stopped after {} steps, checkpoint saved; continue with: lidarpr "
                  "train --resume {}",
                  summary.global_step, run_dir.string()));
}

void run_train(const ConfigArguments& arguments, const TrainOptions& options) {
  if (options.resume.empty()) {
    if (arguments.file.empty()) fail("lidarpr train needs a config file, or --resume <run dir>");
    const auto loaded = load_config(arguments);
    const auto run_dir = start_run(loaded.config);
    stop_if_interrupted(train_into(loaded.config, run_dir, false), run_dir);
    return;
  }
  if (!arguments.file.empty() || !arguments.overrides.empty()) {
    fail(
        "--resume continues a run with the config stored in its folder: give no config file and no "
        "--set");
  }
  stop_if_interrupted(resume_training(options.resume), options.resume);
}

}  // namespace

// Opens the training sequences (and the validation session, appended last), their first
// train.data.frames frames and their cached tensors, then trains into `run_dir`.
train::TrainSummary train_into(const ExperimentConfig& config, const std::filesystem::path& run_dir,
                               bool resume) {
  const auto& data_config = config.train.data;
  const auto& validation_sequence = config.train.validation.sequence;
  // Every name is checked before any sequence is opened: a typo is reported as such.
  for (const auto& name : data_config.sequences)
    require_listed(config, name, "train.data.sequences");
  if (!validation_sequence.empty())
    require_listed(config, validation_sequence, "train.validation.sequence");
  std::vector<OpenedSequence> opened;
  for (const auto& name : data_config.sequences) {
    opened.push_back(open_for_training(config, name, data_config.frames));
    spdlog::info(
        "training on {} frames of {} ({} projection, rotation {})", opened.back().frames.size(),
        name, data_config.projection,
        opened.back().source->rotates_in_cache() ? "from the cached tensors" : "by re-projection");
  }
  std::size_t validation_frames = 0;
  if (!validation_sequence.empty()) {
    // All of the validation session's frames: it is not trained on, so train.data.frames
    // (a training budget) does not apply to it.
    opened.push_back(open_for_training(config, validation_sequence, 0));
    validation_frames = opened.back().frames.size();
  }
  std::vector<data::FrameSet> frame_sets;
  std::vector<const train::FrameSource*> sources;
  for (const auto& o : opened) {
    frame_sets.push_back(o.frames);
    sources.push_back(o.source.get());
  }
  const train::ConcatFrameSource source(sources);
  train::Trainer trainer(config, config::render_experiment(config), run_dir,
                         train::join_sequences(frame_sets, data_config.shared_frame), source,
                         validation_frames);
  train::StopOnInterrupt interrupt;
  const train::TrainSummary summary = trainer.run(resume, interrupt.requested());
  if (summary.interrupted) return summary;  // the command says how to continue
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

train::TrainSummary resume_training(const std::filesystem::path& run_dir) {
  const auto config_file = run_dir / "config.yaml";
  if (!std::filesystem::exists(config_file)) {
    fail("--resume {}: not a run folder (no config.yaml in it)", run_dir.string());
  }
  ConfigArguments stored;
  stored.file = config_file.string();
  const auto loaded = load_config(stored);
  attach_log_file(run_dir / "log.txt");
  spdlog::info("resuming run {}", run_dir.string());
  return train_into(loaded.config, run_dir, true);
}

void register_train_commands(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train",
      "Fine-tune the place model: pose-aware triplets, hard-negative mining, AdamW (LoRA and head "
      "groups), validation Recall@1, checkpoints; Ctrl-C saves and stops, twice quits at once");
  auto arguments = add_config_arguments(*command, false);
  auto options = std::make_shared<TrainOptions>();
  command->add_option("--resume", options->resume,
                      "continue the run in this folder from its last checkpoint");
  command->callback([arguments, options] { run_train(*arguments, *options); });
}

}  // namespace lidarpr::app
