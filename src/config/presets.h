#pragma once
/// \file
/// Named evaluation presets (`eval.preset`): the protocols of the paper and of its peers as
/// sets of `eval` keys, each with its source. The loader expands a preset under the
/// config's own `eval` keys, so a key written in the config still wins over the preset
/// (e.g. `preset: scancontext` with `positive_distance: 5` for Scan Context's later
/// evaluator). docs/evaluation.md ("Presets") lists them.

#include <string>
#include <vector>

#include "config/value.h"

namespace lidarpr::config {

struct EvalPreset {
  std::string name;         ///< The value of eval.preset
  std::string description;  ///< One line: whose protocol, and where it is defined
  std::string yaml;         ///< The `eval` keys it sets, with comments naming each source
};

/// Every preset, in documentation order.
const std::vector<EvalPreset>& eval_presets();

/// The preset named `name`, or nullptr.
const EvalPreset* find_eval_preset(const std::string& name);

/// The names of every preset, for the schema's one_of check.
std::vector<std::string> eval_preset_names();

/// When `tree` has `eval.preset` naming a preset, puts the preset's keys under the tree's
/// own `eval` keys (the tree wins). Unknown names are left for the schema to report.
void expand_eval_preset(Value& tree);

}  // namespace lidarpr::config
