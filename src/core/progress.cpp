#include "core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

namespace lidarpr {

ProgressBar::ProgressBar(std::string label, std::uint64_t total, ProgressMode mode,
                         double line_interval_s, std::FILE* stream)
    : label_(std::move(label)),
      total_(total),
      redraw_(mode == ProgressMode::kBar ||
              (mode == ProgressMode::kAuto && ::isatty(::fileno(stream)) == 1)),
      enabled_(mode != ProgressMode::kOff),
      line_interval_s_(line_interval_s),
      stream_(stream),
      start_(std::chrono::steady_clock::now()),
      last_render_(start_) {}

ProgressBar::~ProgressBar() {
  finish();
}

std::string ProgressBar::format_duration(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "?";
  auto total = static_cast<long>(seconds + 0.5);
  long hours = total / 3600, minutes = (total / 60) % 60, secs = total % 60;
  if (hours > 0) return fmt::format("{}:{:02}:{:02}", hours, minutes, secs);
  return fmt::format("{}:{:02}", minutes, secs);
}

void ProgressBar::advance(std::uint64_t steps) {
  done_.fetch_add(steps);
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_render_).count();
  if (since < (redraw_ ? 0.1 : line_interval_s_)) return;
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;
  last_render_ = now;
  render(false);
}

void ProgressBar::set_status(std::string status) {
  std::lock_guard lock(mutex_);
  status_ = std::move(status);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_) render(true);
}

void ProgressBar::render(bool final_line) {
  const std::uint64_t done = done_.load();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string counts = total_ > 0 ? fmt::format("{}/{}", done, total_) : fmt::format("{}", done);
  std::string timing = fmt::format("{:.1f}/s {}", rate, format_duration(elapsed));
  if (total_ > 0 && !final_line && rate > 0) {
    timing +=
        " ETA " + format_duration(static_cast<double>(total_ - std::min(done, total_)) / rate);
  }
  std::string bar;
  if (total_ > 0) {
    constexpr int kWidth = 24;
    const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
    const int filled = static_cast<int>(fraction * kWidth);
    bar = fmt::format("[{}{}] {:3.0f}% ", std::string(static_cast<std::size_t>(filled), '#'),
                      std::string(static_cast<std::size_t>(kWidth - filled), '.'), 100 * fraction);
  }
  std::string line = fmt::format("{} {}{} {}{}{}", label_, bar, counts, timing,
                                 status_.empty() ? "" : "  ", status_);
  if (redraw_) {
    fmt::print(stream_, "\r\033[K{}{}", line, final_line ? "\n" : "");
  } else {
    fmt::print(stream_, "{}\n", line);
  }
  std::fflush(stream_);
}

}  // namespace lidarpr
