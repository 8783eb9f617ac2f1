#pragma once
/// \file
/// The loader's last steps for `eval.batch`: grids (`eval.batch_grid`, describers x
/// sequences x presets of one dataset) become ordinary entries, and entries with their own
/// preset get their eval section resolved. So the batch runner (module eval) sees plain
/// entries, and a rendered config (the run folder's config.yaml) lists every entry.

#include <string>

#include "config/value.h"
#include "eval/eval_config.h"

namespace lidarpr::config {

/// Appends the entries of every grid to `eval.batch` (after the listed ones) and clears
/// `eval.batch_grid`. Throws lidarpr::Error naming the grid's key for an unknown
/// placeholder, an unreadable published file or a name used twice.
void expand_batch_grids(eval::EvalConfig& eval);

/// Replaces {dataset}, {sequence}, ... in `text` by `values`; `key` names the template in
/// errors (an unknown placeholder, an unclosed brace).
std::string fill_template(const std::string& text,
                          const std::vector<std::pair<std::string, std::string>>& values,
                          const std::string& key);

}  // namespace lidarpr::config
