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
  SerialWorker();
  /// Runs every task still queued, then joins the thread. Must not run on the worker's
  /// thread (from a task).
  ~SerialWorker();
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;

  /// Queues `task` unless `capacity` (>= 1) tasks already wait (the one running not
  /// counted): false then, and `task` dropped. The bound is per call, so a caller may change
  /// it between calls. A task must not throw: an exception escaping it terminates the
  /// process, as in std::thread.
  bool try_submit(std::function<void()> task, std::size_t capacity);
  /// Blocks until no task waits or runs. Must not be called from a task.
  void wait_idle();
  /// Tasks waiting or running.
  std::size_t outstanding() const;
  /// True on the worker's own thread (inside a task).
  bool on_worker_thread() const { return std::this_thread::get_id() == thread_.get_id(); }

 private:
  void run();

  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<std::function<void()>> queue_;
  bool running_task_ = false;
  bool stopping_ = false;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace lidarpr
