#include <spdlog/spdlog.h>

#include <chrono>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "distributed/launcher.h"
#include "distributed/world.h"
#include "experiment/run_folder.h"

namespace lidarpr::app {

std::shared_ptr<ConfigArguments> add_config_arguments(CLI::App& command, bool file_required) {
  auto arguments = std::make_shared<ConfigArguments>();
  auto* file = command.add_option(
      "config", arguments->file,
      file_required ? "YAML config file" : "YAML config file (omit to use the defaults)");
  if (file_required) file->required();
  command
      .add_option("--set", arguments->overrides,
                  "Override a key, e.g. --set train.optimizer.head.lr=1e-4 (repeatable; values in "
                  "YAML flow syntax: [1, 2], {a: 1})")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  return arguments;
}

void add_model_options(CLI::App& command, std::string& checkpoint, std::string& projection) {
  command.add_option("--checkpoint", checkpoint,
                     "model checkpoint written by `lidarpr train` (default: the untrained model, "
                     "NetVLAD initialised by k-means on the first sequence)");
  command.add_option("--projection", projection,
                     "cached projection fed to the model: bev, polar, range or front (default: "
                     "train.data.projection)");
}

config::LoadedExperiment load_config(const ConfigArguments& arguments) {
  std::optional<std::filesystem::path> file;
  if (!arguments.file.empty()) file = arguments.file;
  return experiment::load(file, arguments.overrides);
}

void launch_workers(const ExperimentConfig& config, int workers, const char* what) {
  if (distributed::world_from_environment().distributed()) {
    fail(
        "--nproc-per-node starts the workers itself, but WORLD_SIZE is set: this process is "
        "already a worker (drop --nproc-per-node when torchrun or a cluster starts lidarpr)");
  }
  const auto arguments =
      distributed::without_option(distributed::own_arguments(), "--nproc-per-node");
  const auto result = distributed::launch_local_workers(workers, arguments,
                                                        config.train.distributed.timeout_s + 10.0);
  if (result.exit_code == 130)
    throw Interrupted("the workers stopped after saving: " + result.summary);
  if (result.exit_code != 0) {
    fail("data-parallel {} with {} workers failed: {}", what, workers, result.summary);
  }
}

std::unique_ptr<distributed::ProcessGroup> join_world(const ExperimentConfig& config,
                                                      const char* what) {
  const auto world = distributed::world_from_environment();
  if (!world.distributed()) return nullptr;
  if (world.rank > 0) spdlog::set_level(spdlog::level::warn);
  const std::string device = distributed::rank_device(config.model.device, world.local_rank);
  auto group = distributed::ProcessGroup::connect(
      world, config.train.distributed.backend, device,
      std::chrono::milliseconds(static_cast<long>(config.train.distributed.timeout_s * 1000)));
  spdlog::info("data-parallel {}: rank {} of {} ({}, {})", what, world.rank, world.world_size,
               group->backend_name(), device);
  return group;
}

}  // namespace lidarpr::app
