#pragma once
/// \file
/// Console and file logging through spdlog. Modules log with spdlog::info(...) etc. on the
/// default logger; the application calls init_logging once and attach_log_file when it
/// has a run directory.

#include <filesystem>

#include "core/output_config.h"

namespace lidarpr {

/// Console logging to stderr at `level` (stdout stays free for command output).
void init_logging(LogLevel level);

/// Also writes every message (debug and above) to `path`, appending.
void attach_log_file(const std::filesystem::path& path);

}  // namespace lidarpr
