#include "recognition/ivf_training.h"

#include <faiss/Index.h>
#include <omp.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>

#include "core/error.h"
#include "recognition/map_index.h"
#include "recognition/single_threaded.h"

namespace lidarpr::recognition {

BackgroundIvfTraining::BackgroundIvfTraining(MapIndexConfig config,
                                             std::shared_ptr<const RowStore> rows,
                                             std::size_t snapshot)
    : config_(std::move(config)), rows_(std::move(rows)), snapshot_(snapshot) {
  LIDARPR_CHECK(snapshot_ <= rows_->size(), "a training snapshot of {} rows of {}", snapshot_,
                rows_->size());
  worker_ = std::thread([this] { run(); });
}

BackgroundIvfTraining::~BackgroundIvfTraining() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    if (state_ == State::kReady) state_ = State::kStopping;
  }
  changed_.notify_all();
  worker_.join();
}

void BackgroundIvfTraining::add_rows(std::size_t end) {
  rows_->runs(indexed_, end, [&](const float* run, std::size_t n) {
    fresh_->add(static_cast<faiss::Index::idx_t>(n), run);
  });
  indexed_ = end;
}

void BackgroundIvfTraining::run() {
  // The owner's thread keeps a core of its own: its add() must not wait for one. On Linux
  // a thread's nice value is its own: the lowest, so that the owner (and the robot's
  // other threads) take the core back at once when they wake.
  omp_set_num_threads(std::max(1, omp_get_num_procs() - 1));
#if defined(__linux__)
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
#endif
  try {
    fresh_ = train_ivf(config_, *rows_, snapshot_);
    indexed_ = snapshot_;
    for (;;) {
      // Rounds of carry-over while the owner is far ahead (it goes on appending meanwhile).
      for (std::size_t end = rows_->published();
           end - indexed_ > kCarryAtHandOver && !stopping_.load(); end = rows_->published()) {
        add_rows(end);
      }
      std::unique_lock lock(mutex_);
      if (stopping_) return;
      state_ = State::kReady;
      changed_.notify_all();
      changed_.wait(lock, [&] { return state_ != State::kReady; });
      if (state_ == State::kGoOn) {
        state_ = State::kWorking;
        continue;
      }
      if (state_ == State::kStopping) return;
      // Taken: the owner hands the index it replaced back, freed here, off its thread.
      changed_.wait(lock, [&] { return retire_handed_ || stopping_.load(); });
      std::unique_ptr<faiss::Index> old = std::move(retired_);
      lock.unlock();
      return;  // `old` freed here
    }
  } catch (...) {
    std::lock_guard lock(mutex_);
    failure_ = std::current_exception();
    state_ = State::kFailed;
    changed_.notify_all();
  }
}

std::unique_ptr<faiss::Index> BackgroundIvfTraining::hand_over(std::unique_lock<std::mutex>&) {
  if (state_ == State::kFailed) {
    state_ = State::kStopping;  // rethrown once; the worker has returned
    std::rethrow_exception(failure_);
  }
  // The worker stopped within kCarryAtHandOver rows; the owner may have added a few since.
  const std::size_t left = rows_->size() - indexed_;
  if (left > 2 * kCarryAtHandOver) {
    state_ = State::kGoOn;
    changed_.notify_all();
    return nullptr;
  }
  {
    SingleThreaded one;
    add_rows(rows_->size());
  }
  state_ = State::kTaken;
  changed_.notify_all();
  return std::move(fresh_);
}

std::unique_ptr<faiss::Index> BackgroundIvfTraining::take_if_ready() {
  const State state = state_.load();
  if (state != State::kReady && state != State::kFailed) return nullptr;
  std::unique_lock lock(mutex_);
  return hand_over(lock);
}

std::unique_ptr<faiss::Index> BackgroundIvfTraining::wait() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return state_ == State::kReady || state_ == State::kFailed; });
    if (auto fresh = hand_over(lock)) return fresh;
  }
}

void BackgroundIvfTraining::retire(std::unique_ptr<faiss::Index> old) {
  {
    std::lock_guard lock(mutex_);
    retired_ = std::move(old);
    retire_handed_ = true;
  }
  changed_.notify_all();
}

}  // namespace lidarpr::recognition
