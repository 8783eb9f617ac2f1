#pragma once
/// \file
/// Loading, printing and documenting an ExperimentConfig.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment_config.h"
#include "config/value.h"

namespace lidarpr::describe {
struct DescribeSettings;  // describe/describe_settings.h: included where it is used
}

namespace lidarpr::config {

struct KeyDoc;

struct LoadedExperiment {
  ExperimentConfig config;
  Value tree;          ///< The merged tree the config was bound from (with sources)
  std::string origin;  ///< The file given, or "defaults"
};

/// Loads `file` (with its bases; defaults only when absent), applies `overrides` and binds
/// strictly. Throws lidarpr::Error listing every problem.
LoadedExperiment load_experiment(const std::optional<std::filesystem::path>& file,
                                 const std::vector<std::string>& overrides);

/// The fully resolved config as YAML (every key, defaults included).
std::string render_experiment(const ExperimentConfig& config);

/// The sections the describe module reads (`lidarpr export`, `eval` of the model, `run`).
describe::DescribeSettings describe_settings(const ExperimentConfig& config);

/// The resolved values of `keys` (dotted paths such as "train" or "eval.normalize"), one
/// "key: value" block each, in the order given: the text a stage's up-to-date check
/// compares, so only the keys that shape a stage's output decide whether it reruns.
/// Throws InternalError for a path that names no key.
std::string render_keys(const ExperimentConfig& config, const std::vector<std::string>& keys);

/// Every key with type, default and description, in schema order.
std::vector<KeyDoc> experiment_keys();

}  // namespace lidarpr::config
