#pragma once
/// \file
/// The pipeline of `lidarpr run` (YAML section `run`): which stages an experiment runs and
/// where their shared outputs go. It belongs to no module: each stage is one module's
/// command (cache build, train, export, eval).

#include <optional>
#include <string>
#include <vector>

namespace lidarpr {

/// The stages of `lidarpr run`, in the order they run.
enum class Stage { kCache, kTrain, kExport, kEval };

/// "cache", "train", "export", "eval".
inline const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::kCache:
      return "cache";
    case Stage::kTrain:
      return "train";
    case Stage::kExport:
      return "export";
    case Stage::kEval:
      return "eval";
  }
  return "?";
}

/// The stage named `name` (as stage_name() writes it), or nullopt.
inline std::optional<Stage> parse_stage(const std::string& name) {
  for (Stage stage : {Stage::kCache, Stage::kTrain, Stage::kExport, Stage::kEval}) {
    if (name == stage_name(stage)) return stage;
  }
  return std::nullopt;
}

struct RunConfig {
  /// Stages of `lidarpr run`, in pipeline order; eval evaluates the banks of export.
  std::vector<Stage> stages = {Stage::kCache, Stage::kTrain, Stage::kExport, Stage::kEval};
  /// Sequences exported and evaluated (the first is the inter regime's database); empty =
  /// dataset.sequences.
  std::vector<std::string> sequences;
  /// Bank store of the export stage, one folder per sequence; empty =
  /// <output.root>/<experiment>/banks.
  std::string banks;
};

}  // namespace lidarpr
