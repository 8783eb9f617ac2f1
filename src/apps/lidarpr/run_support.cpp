#include "apps/lidarpr/commands.h"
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

config::LoadedExperiment load_config(const ConfigArguments& arguments) {
  std::optional<std::filesystem::path> file;
  if (!arguments.file.empty()) file = arguments.file;
  return experiment::load(file, arguments.overrides);
}

}  // namespace lidarpr::app
