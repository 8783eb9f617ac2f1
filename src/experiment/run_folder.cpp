#include "experiment/run_folder.h"

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/logging.h"
#include "core/run_directory.h"
#include "core/version.h"

namespace lidarpr::experiment {

config::LoadedExperiment load(const std::optional<std::filesystem::path>& file,
                              const std::vector<std::string>& overrides) {
  auto loaded = config::load_experiment(file, overrides);
  init_logging(loaded.config.output.log_level);
  return loaded;
}

std::filesystem::path start_run(const ExperimentConfig& config) {
  auto folder = create_run_directory(config.output.root, config.experiment);
  atomic_write_file(folder / "config.yaml", config::render_experiment(config));
  attach_log_file(folder / "log.txt");
  spdlog::info("run folder {}", folder.string());
  spdlog::debug("{}", version_string());
  return folder;
}

}  // namespace lidarpr::experiment
