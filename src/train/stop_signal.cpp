#include "train/stop_signal.h"

#include <unistd.h>

#include "core/error.h"

namespace lidarpr::train {

namespace {

std::atomic<bool> g_stop_requested{false};
std::atomic<bool> g_installed{false};

extern "C" void on_interrupt(int) {
  if (g_stop_requested.exchange(true)) {
    constexpr char kMessage[] = "\ninterrupted twice: exiting without saving\n";
    const auto ignored = ::write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
    (void)ignored;
    ::_exit(130);
  }
  constexpr char kMessage[] =
      "\ninterrupt: finishing the current step and saving (again to quit now)\n";
  const auto ignored = ::write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  (void)ignored;
}

}  // namespace

StopOnInterrupt::StopOnInterrupt() {
  LIDARPR_CHECK(!g_installed.exchange(true), "a StopOnInterrupt is already alive");
  g_stop_requested = false;
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &previous_);
}

StopOnInterrupt::~StopOnInterrupt() {
  sigaction(SIGINT, &previous_, nullptr);
  g_installed = false;
}

const std::atomic<bool>& StopOnInterrupt::requested() const {
  return g_stop_requested;
}

}  // namespace lidarpr::train
