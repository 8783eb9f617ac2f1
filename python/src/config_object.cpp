#include <optional>

#include "bindings.h"

namespace lidarpr::python {

std::shared_ptr<Config> config_or_defaults(const std::shared_ptr<Config>& config) {
  if (config) return config;
  return std::make_shared<Config>(Config{config::load_experiment(std::nullopt, {})});
}

}  // namespace lidarpr::python
