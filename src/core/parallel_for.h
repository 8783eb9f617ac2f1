#pragma once
/// \file
/// The loop every multi-threaded stage of lidarpr runs: items handed out in order from one
/// shared counter to a few threads, the first error stopping the rest.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace lidarpr {

/// Calls work(i) once for every i in [0, count) on `threads` threads (the calling thread is
/// one of them; at most `count`). When a call throws, no thread takes a new item, and the
/// first exception is rethrown once every thread has finished its current item.
template <typename Work>
void parallel_for(std::size_t count, unsigned threads, const Work& work) {
  const std::size_t workers = std::max<std::size_t>(1, std::min<std::size_t>(threads, count));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  const auto run = [&] {
    while (!stop.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        work(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        stop.store(true);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(run);
  run();
  for (auto& thread : pool) thread.join();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace lidarpr
