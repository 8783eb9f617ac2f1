// `lidarpr train <config>` and `lidarpr train --resume <run dir>`: fine-tunes the place
// model on projection tensors from the cache (sections `dataset`, `preprocess`,
// `projection`, `cache`, `model`, `train`).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "distributed/launcher.h"
#include "distributed/process_group.h"
#include "experiment/run_folder.h"
#include "experiment/stages.h"

namespace lidarpr::app {
namespace {

struct TrainOptions {
  std::string resume;
  int nproc_per_node = 1;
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
  distributed::world_from_environment();  // a malformed worker environment fails first
  if (options.resume.empty()) {
    if (arguments.file.empty()) fail("lidarpr train needs a config file, or --resume <run dir>");
    const auto loaded = load_config(arguments);
    if (options.nproc_per_node > 1) {
      return launch_workers(loaded.config, options.nproc_per_node, "training");
    }
    const auto group = join_world(loaded.config, "training");
    // Rank 0 makes the run folder and tells the others where it is.
    std::filesystem::path run_dir;
    if (!group || group->rank() == 0) run_dir = experiment::start_run(loaded.config);
    if (group) run_dir = group->share_text(run_dir.string(), 0, "run_dir");
    stop_if_interrupted(experiment::train_into(loaded.config, run_dir, false, group.get()),
                        run_dir);
    return;
  }
  if (!arguments.file.empty() || !arguments.overrides.empty()) {
    fail(
        "--resume continues a run with the config stored in its folder: give no config file and no "
        "--set");
  }
  const auto stored = experiment::load_run_config(options.resume);
  if (options.nproc_per_node > 1) {
    return launch_workers(stored.config, options.nproc_per_node, "training");
  }
  const auto group = join_world(stored.config, "training");
  stop_if_interrupted(experiment::resume_training(options.resume, group.get()), options.resume);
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
  command
      ->add_option("--nproc-per-node", options->nproc_per_node,
                   "data-parallel training in N local worker processes (Gloo on CPU, NCCL on "
                   "GPUs; one GPU each); torchrun and clusters start workers through RANK, "
                   "WORLD_SIZE, MASTER_ADDR, MASTER_PORT instead")
      ->check(CLI::Range(1, 256));
  command->callback([arguments, options] { run_train(*arguments, *options); });
}

}  // namespace lidarpr::app
