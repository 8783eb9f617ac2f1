#include "core/serial_worker.h"

#include "core/error.h"

namespace lidarpr {

SerialWorker::SerialWorker() {
  thread_ = std::thread([this] { run(); });
}

SerialWorker::~SerialWorker() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool SerialWorker::try_submit(std::function<void()> task, std::size_t capacity) {
  LIDARPR_CHECK(capacity >= 1, "a SerialWorker queue needs room for one task, got {}", capacity);
  {
    std::lock_guard lock(mutex_);
    if (queue_.size() >= capacity) return false;
    queue_.push_back(std::move(task));
  }
  wake_.notify_one();
  return true;
}

void SerialWorker::wait_idle() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return queue_.empty() && !running_task_; });
}

std::size_t SerialWorker::outstanding() const {
  std::lock_guard lock(mutex_);
  return queue_.size() + (running_task_ ? 1 : 0);
}

void SerialWorker::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and nothing left to run
    std::function<void()> task = std::move(queue_.front());
    queue_.pop_front();
    running_task_ = true;
    lock.unlock();
    task();
    task = nullptr;  // its captures destroyed without the lock held
    lock.lock();
    running_task_ = false;
    if (queue_.empty()) idle_.notify_all();
  }
}

}  // namespace lidarpr
