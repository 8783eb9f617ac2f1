#pragma once
/// \file
/// Worker threads that assemble image batches ahead of the model (the trainer's tuple
/// batches, the mining and validation passes), so the model never waits on I/O or
/// rotation. Batches come out in order; at most `prefetch` are held ahead. The time the
/// consumer spends waiting in next() is measured (the "share of time waiting for data").
/// Torch-free.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "train/epoch_plan.h"
#include "train/frame_source.h"

namespace lidarpr::train {

/// One assembled batch: images [count, C, H, W] float32, in request order.
struct ImageBatch {
  std::size_t index = 0;  ///< Position in the list of batches given to the loader
  std::size_t count = 0;  ///< Images
  ImageShape shape;
  std::vector<float> pixels;
};

class BatchLoader {
 public:
  /// Starts `workers` threads that load `batches[first..]` from `source`.
  BatchLoader(const FrameSource& source, std::vector<std::vector<ImageRequest>> batches,
              std::size_t first, int workers, int prefetch);
  /// Stops and joins the workers (batches not taken are dropped).
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  /// The next batch in order; nothing after the last. Rethrows a worker's error (a bad
  /// cache record), with the frame named.
  std::optional<ImageBatch> next();

  /// Seconds next() spent blocked waiting for a batch.
  double wait_seconds() const { return wait_seconds_; }

 private:
  void work();

  const FrameSource& source_;
  std::vector<std::vector<ImageRequest>> batches_;
  std::size_t next_to_load_;
  std::size_t next_to_give_;
  std::size_t prefetch_;
  std::map<std::size_t, ImageBatch> ready_;
  std::exception_ptr error_;
  bool stopping_ = false;
  std::mutex mutex_;
  std::condition_variable ready_changed_;
  std::condition_variable space_freed_;
  double wait_seconds_ = 0.0;
  std::vector<std::thread> threads_;
};

/// Consecutive batches of `batch_size` unrotated frames covering `frames`.
std::vector<std::vector<ImageRequest>> frame_batches(const std::vector<std::size_t>& frames,
                                                     std::size_t batch_size);

}  // namespace lidarpr::train
