#pragma once
/// \file
/// YAML binding of core's OutputConfig (section `output`).

#include "config/schema.h"
#include "core/output_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<OutputConfig> {
  static void describe(Fields<OutputConfig>& f) {
    f.add("root", &OutputConfig::root, "folder that holds run directories").non_empty();
    f.add_enum("log_level", &OutputConfig::log_level,
               {{"trace", LogLevel::kTrace},
                {"debug", LogLevel::kDebug},
                {"info", LogLevel::kInfo},
                {"warn", LogLevel::kWarn},
                {"error", LogLevel::kError}},
               "console verbosity; the run's log file always keeps debug messages");
    f.add_enum("progress", &OutputConfig::progress,
               {{"auto", ProgressMode::kAuto},
                {"bar", ProgressMode::kBar},
                {"lines", ProgressMode::kLines},
                {"off", ProgressMode::kOff}},
               "progress display: auto = a bar on a terminal, periodic lines otherwise");
    f.add("progress_interval", &OutputConfig::progress_interval,
          "seconds between plain progress lines [s]")
        .greater_than(0.0);
  }
};

}  // namespace lidarpr::config
