// `lidarpr pretrain <config>`: trains every weight of a backbone on other worlds (section
// `pretrain`) and writes it as a TorchScript backbone file.

#include <fmt/format.h>

#include <memory>

#include "apps/lidarpr/commands.h"
#include "core/error.h"
#include "experiment/pretrain.h"
#include "train/stop_signal.h"

namespace lidarpr::app {
namespace {

struct PretrainOptions {
  bool force = false;
};

void run_pretrain(const ConfigArguments& arguments, const PretrainOptions& options) {
  const auto loaded = load_config(arguments);
  train::StopOnInterrupt interrupt;
  const auto outcome = experiment::pretrain_backbone(loaded.config, arguments.overrides,
                                                     options.force, interrupt.requested());
  if (outcome.interrupted) {
    throw Interrupted(fmt::format(
        "pretraining stopped after {} of {} steps; nothing written to {} (the steps are in {}); "
        "run the command again to pretrain from the start",
        outcome.summary.steps.size(), loaded.config.pretrain.steps, outcome.backbone.string(),
        outcome.run_dir.string()));
  }
}

}  // namespace

void register_pretrain_commands(CLI::App& app) {
  auto* command = app.add_subcommand(
      "pretrain",
      "Train every weight of model.backbone on other worlds (section `pretrain`: simulated or "
      "recorded, all projections in turn) and write it as a TorchScript backbone; skipped when "
      "pretrain.output records the same inputs");
  auto arguments = add_config_arguments(*command, true);
  auto options = std::make_shared<PretrainOptions>();
  command->add_flag("--force", options->force, "pretrain even when pretrain.output is up to date");
  command->callback([arguments, options] { run_pretrain(*arguments, *options); });
}

}  // namespace lidarpr::app
