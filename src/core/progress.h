#pragma once
/// \file
/// Progress reporting for long loops: a redrawn bar (count, rate, ETA) on a terminal,
/// plain periodic lines when stderr is a file or pipe (CI logs stay readable).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

#include "core/output_config.h"

namespace lidarpr {

class ProgressBar {
 public:
  /// `total` 0 means unknown (no percentage or ETA). Output goes to `stream` (stderr).
  ProgressBar(std::string label, std::uint64_t total, ProgressMode mode = ProgressMode::kAuto,
              double line_interval_s = 5.0, std::FILE* stream = stderr);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Thread-safe; redraws at most ~10 times a second.
  void advance(std::uint64_t steps = 1);
  /// Extra text shown after the counters, e.g. "loss 0.231".
  void set_status(std::string status);
  /// Prints the final line (also done by the destructor).
  void finish();

  std::uint64_t done() const { return done_.load(); }

  /// "1:02:03" or "2:03".
  static std::string format_duration(double seconds);

 private:
  void render(bool final_line);

  std::string label_;
  std::uint64_t total_;
  bool redraw_;
  bool enabled_;
  double line_interval_s_;
  std::FILE* stream_;
  std::atomic<std::uint64_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_render_;
  std::mutex mutex_;
  std::string status_;
  bool finished_ = false;
};

}  // namespace lidarpr
