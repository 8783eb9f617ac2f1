#pragma once
/// \file
/// Clean interruption of training: while a StopOnInterrupt is alive, the first SIGINT
/// only raises a flag (the trainer finishes its step, saves a checkpoint and returns); a
/// second SIGINT exits the process at once (exit code 130). The flag is the one piece of
/// process-wide state, as signal handlers demand; the trainer itself only sees a
/// `const std::atomic<bool>&`.

#include <atomic>
#include <csignal>

namespace lidarpr::train {

class StopOnInterrupt {
 public:
  /// Installs the handler; only one may be alive at a time.
  StopOnInterrupt();
  /// Restores the previous SIGINT disposition.
  ~StopOnInterrupt();
  StopOnInterrupt(const StopOnInterrupt&) = delete;
  StopOnInterrupt& operator=(const StopOnInterrupt&) = delete;

  /// Set by the first SIGINT.
  const std::atomic<bool>& requested() const;

 private:
  struct sigaction previous_ {};
};

}  // namespace lidarpr::train
