#pragma once
/// \file
/// An IVF's training off the caller's thread (place_map.h, loop.index.background_training):
/// a worker thread trains a new index on the map's first `snapshot` rows (train_ivf: the
/// same index a training inside add() makes), then carries over the rows the map appended
/// meanwhile, in rounds, until at most kCarryAtHandOver are left. The map's owner polls
/// take_if_ready() from add(): once the worker is that close, the call adds the last rows
/// itself (a few hundred at most, well under a millisecond) and returns the index, which
/// then holds every row; the owner swaps it in and hands the old index back through
/// retire(), freed by the worker (freeing a million entries' lists takes milliseconds).
///
///   BackgroundIvfTraining training(config, rows, rows->size());
///   ... rows->append(...) ...
///   if (auto fresh = training.take_if_ready()) { std::swap(index, fresh);
///   training.retire(std::move(fresh)); }
///
/// Threads: the owner (the map's writer) calls every member; the worker reads only the
/// rows below RowStore::published(). The destructor waits for the worker, which cannot be
/// stopped inside FAISS's k-means (seconds at 1M entries).

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "recognition/loop_config.h"
#include "recognition/row_store.h"

namespace faiss {
struct Index;
}  // namespace faiss

namespace lidarpr::recognition {

class BackgroundIvfTraining {
 public:
  /// Rows the owner adds itself when it takes the index; more left, the worker goes on.
  static constexpr std::size_t kCarryAtHandOver = 256;

  /// Starts the worker on rows [0, snapshot) of `rows` (snapshot <= rows->size()). It uses
  /// all cores but one (at least one): the owner's thread keeps its core.
  BackgroundIvfTraining(MapIndexConfig config, std::shared_ptr<const RowStore> rows,
                        std::size_t snapshot);
  ~BackgroundIvfTraining();
  BackgroundIvfTraining(const BackgroundIvfTraining&) = delete;
  BackgroundIvfTraining& operator=(const BackgroundIvfTraining&) = delete;

  /// Rows the index is trained on.
  std::size_t snapshot() const { return snapshot_; }

  /// The trained index holding every row of the store, once the worker has carried over
  /// all but at most kCarryAtHandOver (the rest added here); nullptr before, without
  /// waiting. Rethrows the worker's failure (e.g. std::bad_alloc), once.
  std::unique_ptr<faiss::Index> take_if_ready();
  /// The same, waiting for the worker.
  std::unique_ptr<faiss::Index> wait();
  /// Hands over the index the trained one replaced, for the worker to free.
  void retire(std::unique_ptr<faiss::Index> old);

 private:
  enum class State { kWorking, kReady, kGoOn, kTaken, kFailed, kStopping };
  void run();
  /// Adds rows [indexed_, end) to fresh_ in the store's runs.
  void add_rows(std::size_t end);
  /// With mutex_ held and the state kReady or kFailed: the index (the last rows added), or
  /// nullptr with the worker sent on when too many are left; rethrows a failure.
  std::unique_ptr<faiss::Index> hand_over(std::unique_lock<std::mutex>& lock);

  const MapIndexConfig config_;
  const std::shared_ptr<const RowStore> rows_;
  const std::size_t snapshot_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::atomic<State> state_{State::kWorking};
  /// The trained index and its rows: the worker's while kWorking, the owner's while kReady.
  std::unique_ptr<faiss::Index> fresh_;
  std::size_t indexed_ = 0;
  std::unique_ptr<faiss::Index> retired_;  ///< Guarded by mutex_
  bool retire_handed_ = false;             ///< Guarded by mutex_
  std::atomic<bool> stopping_{false};      ///< The destructor's; changed under mutex_
  std::exception_ptr failure_;             ///< Set before kFailed
  std::thread worker_;
};

}  // namespace lidarpr::recognition
