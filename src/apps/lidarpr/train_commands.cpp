// `lidarpr train <config>` and `lidarpr train --resume <run dir>`: fine-tunes the place
// model on projection tensors from the cache (sections `dataset`, `preprocess`,
// `projection`, `cache`, `model`, `train`).

#include <algorithm>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "apps/lidarpr/commands.h"
#include "apps/lidarpr/stages.h"
#include "core/error.h"
#include "core/logging.h"
#include "data/open_sequence.h"
#include "projection/cache_builder.h"
#include "projection/sequence_source.h"
#include "projection/types.h"
#include "train/cache_source.h"
#include "train/stop_signal.h"
#include "train/trainer.h"

namespace lidarpr::app {
namespace {

struct TrainOptions {
  std::string resume;
};

void run_train(const ConfigArguments& arguments, const TrainOptions& options) {
  if (options.resume.empty()) {
    if (arguments.file.empty()) fail("lidarpr train needs a config file, or --resume <run dir>");
    const auto loaded = load_config(arguments);
    const auto run_dir = start_run(loaded.config);
    train_into(loaded.config, run_dir, false);
    return;
  }
  if (!arguments.file.empty() || !arguments.overrides.empty()) {
    fail("--resume continues a run with the config stored in its folder: give no config file and no --set");
  }
  resume_training(options.resume);
}

}  // namespace

// Opens the training sequence, its first train.data.frames frames and their cached tensors,
// then trains into `run_dir`.
train::TrainSummary train_into(const ExperimentConfig& config, const std::filesystem::path& run_dir, bool resume) {
  const auto& data_config = config.train.data;
  const auto& sequences = config.dataset.sequences;
  if (std::find(sequences.begin(), sequences.end(), data_config.sequence) == sequences.end()) {
    fail("train.data.sequence '{}' is not one of dataset.sequences [{}]", data_config.sequence,
         fmt::join(sequences, ", "));
  }
  const auto sequence = data::open_sequence(config.dataset, data_config.sequence);
  sequence->require_poses("training (positives and negatives come from the poses)");
  std::size_t count = sequence->size();
  if (data_config.frames > 0) {
    if (static_cast<std::size_t>(data_config.frames) > sequence->size()) {
      fail("train.data.frames = {} but sequence {} has {} frames (after dataset.selection)", data_config.frames,
           sequence->id(), sequence->size());
    }
    count = static_cast<std::size_t>(data_config.frames);
  }
  data::FrameSet all = data::frame_set_of(*sequence);
  all.positions.resize(count);
  all.times.resize(count);
  all.frame_ids.resize(count);

  const auto kind = projection::parse_projection(data_config.projection);
  const projection::CacheSettings settings{config.preprocess, config.projection, config.cache};
  auto cache = with_context(
      fmt::format("opening the {} cache of {} for train.data.projection (build it with `lidarpr cache build`)",
                  data_config.projection, sequence->id()),
      [&] { return projection::open_cache(projection::frame_source(*sequence), settings, kind); });
  const train::CacheFrameSource source(std::move(cache), kind, settings, *sequence, count);
  spdlog::info("training on {} frames of {} ({} projection, rotation {})", count, sequence->id(),
               data_config.projection, source.rotates_in_cache() ? "from the cached tensors" : "by re-projection");

  train::Trainer trainer(config, config::render_experiment(config), run_dir, std::move(all), source);
  train::StopOnInterrupt interrupt;
  const train::TrainSummary summary = trainer.run(resume, interrupt.requested());
  if (summary.interrupted) {
    fmt::print("interrupted after {} steps; continue with: lidarpr train --resume {}\n", summary.global_step,
               run_dir.string());
    return summary;
  }
  fmt::print("trained {} epochs ({} steps); best validation Recall@1 {}; checkpoints: {} (best), {} (last)\n",
             summary.epochs_completed, summary.global_step,
             summary.best_recall >= 0 ? fmt::format("{:.4f} at epoch {}", summary.best_recall, summary.best_epoch + 1)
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
      "train", "Fine-tune the place model: pose-aware triplets, hard-negative mining, AdamW (LoRA and head "
               "groups), validation Recall@1, checkpoints; Ctrl-C saves and stops, twice quits at once");
  auto arguments = add_config_arguments(*command, false);
  auto options = std::make_shared<TrainOptions>();
  command->add_option("--resume", options->resume, "continue the run in this folder from its last checkpoint");
  command->callback([arguments, options] { run_train(*arguments, *options); });
}

}  // namespace lidarpr::app
