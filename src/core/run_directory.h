#pragma once
/// \file
/// Run directories: `<root>/<experiment>/<YYYYmmdd-HHMMSS>/`. Creation is exclusive, so
/// two runs started in the same second get "-2", "-3" suffixes instead of sharing (and
/// overwriting) one folder.

#include <chrono>
#include <filesystem>
#include <string>

namespace lidarpr {

/// Creates and returns a new, empty run directory. Throws lidarpr::Error when `root`
/// cannot be created or `experiment` is not a plain name.
std::filesystem::path create_run_directory(
    const std::filesystem::path& root, const std::string& experiment,
    std::chrono::system_clock::time_point when = std::chrono::system_clock::now());

/// "20261213-065100" in local time.
std::string timestamp_for_run(std::chrono::system_clock::time_point when);

/// Validates a name used as one path component (experiment, sequence id): non-empty,
/// no '/', not "." or "..". `what` names it in the error message.
void check_path_component(const std::string& name, const std::string& what);

}  // namespace lidarpr
