#pragma once
/// \file
/// Where runs are written and how they report progress (YAML section `output`).

#include <string>

namespace lidarpr {

enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError };
enum class ProgressMode { kAuto, kBar, kLines, kOff };

struct OutputConfig {
  std::string root = "outputs";          ///< Run directories go to <root>/<experiment>/<time>/
  LogLevel log_level = LogLevel::kInfo;  ///< Console verbosity (the log file keeps debug)
  ProgressMode progress = ProgressMode::kAuto;  ///< auto: a bar on a terminal, lines otherwise
  double progress_interval = 5.0;               ///< Seconds between plain progress lines
};

}  // namespace lidarpr
