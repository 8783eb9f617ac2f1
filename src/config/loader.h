#pragma once
/// \file
/// Reads configuration files into one Value tree:
/// - `base: other.yaml` or `base: [a.yaml, b.yaml]` includes files by path relative to the
///   including file; bases merge in order, later wins, and the including file wins over
///   all of them. Include cycles are reported with the chain that closes them.
/// - `${NAME}` and `${NAME:-fallback}` in scalars expand environment variables, so a
///   dataset root can be given once for every experiment.
/// - `--set a.b.c=value` overrides: the value is YAML flow syntax (`[1, 2]`, `{k: v}`);
///   `name[i]` addresses a list element.

#include <filesystem>
#include <string>
#include <vector>

#include "config/value.h"

namespace lidarpr::config {

/// Loads `path` and everything it includes. The returned map no longer has `base`.
Value load_config_file(const std::filesystem::path& path);

/// Parses YAML text as if it were the file `origin` (its bases resolve relative to
/// `base_dir`); used for embedded default configs.
Value load_config_text(const std::string& text, const std::string& origin,
                       const std::filesystem::path& base_dir);

/// Applies one "a.b.c=value" override to `root` (a map).
void apply_override(Value& root, const std::string& assignment);

/// Applies overrides in order.
void apply_overrides(Value& root, const std::vector<std::string>& assignments);

}  // namespace lidarpr::config
