// `lidarpr train <config>` and `lidarpr train --resume <run dir>`: fine-tunes the place
// model on projection tensors from the cache (sections `dataset`, `preprocess`,
// `projection`, `cache`, `model`, `train`).

#include <fmt/format.h>

#include <memory>
#include <string>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "experiment/run_folder.h"
#include "experiment/stages.h"

namespace lidarpr::app {
namespace {

struct TrainOptions {
  std::string resume;
};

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
    const auto run_dir = experiment::start_run(loaded.config);
    stop_if_interrupted(experiment::train_into(loaded.config, run_dir, false), run_dir);
    return;
  }
  if (!arguments.file.empty() || !arguments.overrides.empty()) {
    fail(
        "--resume continues a run with the config stored in its folder: give no config file and no "
        "--set");
  }
  stop_if_interrupted(experiment::resume_training(options.resume), options.resume);
}

}  // namespace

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
