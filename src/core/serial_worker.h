#pragma once
/// \file
/// One background thread running submitted tasks in submission order, with a bounded
/// queue: what a real-time caller (a robot's per-scan loop) hands slow work to without ever
/// waiting for it. A full queue refuses the task instead of blocking, and the caller decides
/// what that means.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

namespace lidarpr {

class SerialWorker {
 public:
  /// At most `capacity` tasks wait (the one running not counted); capacity >= 1.
  explicit SerialWorker(std::size_t capacity);
  /// Runs every task still queued, then joins the thread.
  ~SerialWorker();
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;

  /// Queues `task`; false (and `task` dropped) when `capacity` tasks already wait. A task
  /// must not throw: an exception escaping it terminates the process, as in std::thread.
  bool try_submit(std::function<void()> task);
  /// Blocks until no task waits or runs. Must not be called from a task.
  void wait_idle();
  /// Tasks waiting or running.
  std::size_t outstanding() const;
  std::size_t capacity() const { return capacity_; }

 private:
  void run();

  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<std::function<void()>> queue_;
  bool running_task_ = false;
  bool stopping_ = false;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace lidarpr
