#include "train/batch_loader.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"

namespace lidarpr::train {

BatchLoader::BatchLoader(const FrameSource& source, std::vector<std::vector<ImageRequest>> batches,
                         std::size_t first, int workers, int prefetch)
    : source_(source),
      batches_(std::move(batches)),
      next_to_load_(first),
      next_to_give_(first),
      prefetch_(static_cast<std::size_t>(std::max(1, prefetch))) {
  const int count = std::max(1, workers);
  threads_.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) threads_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  space_freed_.notify_all();
  ready_changed_.notify_all();
  for (auto& thread : threads_) thread.join();
}

void BatchLoader::work() {
  const ImageShape shape = source_.shape();
  for (;;) {
    std::size_t index = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_freed_.wait(lock, [&] {
        return stopping_ || error_ || next_to_load_ >= batches_.size() ||
               next_to_load_ < next_to_give_ + prefetch_;
      });
      if (stopping_ || error_ || next_to_load_ >= batches_.size()) return;
      index = next_to_load_++;
    }
    ImageBatch batch;
    batch.index = index;
    batch.shape = shape;
    batch.count = batches_[index].size();
    try {
      batch.pixels.resize(batch.count * shape.elements());
      for (std::size_t i = 0; i < batch.count; ++i) {
        const ImageRequest& request = batches_[index][i];
        source_.read_perturbed(request.frame, request.yaw_rad, request.points,
                               batch.pixels.data() + i * shape.elements());
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
      ready_changed_.notify_all();
      space_freed_.notify_all();
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ready_.emplace(index, std::move(batch));
    }
    ready_changed_.notify_all();
  }
}

std::optional<ImageBatch> BatchLoader::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_to_give_ >= batches_.size()) return std::nullopt;
  const auto start = std::chrono::steady_clock::now();
  ready_changed_.wait(lock, [&] { return error_ || ready_.count(next_to_give_) > 0; });
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Batches finished before a worker failed are still served, in order.
  if (ready_.count(next_to_give_) == 0) std::rethrow_exception(error_);
  auto node = ready_.extract(next_to_give_);
  ++next_to_give_;
  lock.unlock();
  space_freed_.notify_all();
  return std::move(node.mapped());
}

std::vector<std::vector<ImageRequest>> frame_batches(const std::vector<std::size_t>& frames,
                                                     std::size_t batch_size) {
  LIDARPR_CHECK(batch_size > 0, "batch size 0");
  std::vector<std::vector<ImageRequest>> batches;
  for (std::size_t begin = 0; begin < frames.size(); begin += batch_size) {
    std::vector<ImageRequest> batch;
    for (std::size_t i = begin; i < std::min(frames.size(), begin + batch_size); ++i) {
      batch.push_back({frames[i], 0.0, {}});
    }
    batches.push_back(std::move(batch));
  }
  return batches;
}

}  // namespace lidarpr::train
