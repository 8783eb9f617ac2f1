#pragma once
/// \file
/// Float rows that never move once written: a place map's descriptors when its index does not
/// keep them as floats (an IVF, an HNSW over a compressed storage). Rows live in chunks of a
/// fixed number of rows, so appending never copies what is there (a vector of a million
/// 128-D rows would copy 512 MB when it grows, stalling the add that grows it for tens of
/// ms), and a background IVF training can read the rows of its snapshot while the map goes on
/// appending (ivf_training.h).
///
/// Layout: component j of row i is at row(i)[j], rows i and i + 1 are contiguous within a
/// chunk (runs(): the contiguous runs of a range).
///
/// Threads: one owner appends and reads; any other thread may call published() and runs()
/// over rows below published() while the owner appends.

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace lidarpr::recognition {

class RowStore {
 public:
  /// Rows of `width` floats (>= 1); chunks of about 256 KiB (at least one row).
  explicit RowStore(std::size_t width);
  RowStore(const RowStore&) = delete;
  RowStore& operator=(const RowStore&) = delete;

  std::size_t width() const { return width_; }
  /// Rows appended (the owner's view).
  std::size_t size() const { return size_.load(std::memory_order_relaxed); }
  /// Rows appended and fully written, for other threads: every row below it may be read.
  std::size_t published() const { return size_.load(std::memory_order_acquire); }

  /// Row `i` (< size()), `width()` floats. The owner's.
  const float* row(std::size_t i) const {
    return chunks_[i / rows_per_chunk_].get() + (i % rows_per_chunk_) * width_;
  }
  /// Appends one row of width() floats. The owner's.
  void append(const float* row);
  /// Appends `count` rows, row-major. The owner's.
  void append(const float* rows, std::size_t count);
  /// Copies rows [begin, end) to `out` (row-major, (end - begin) * width() floats).
  void copy(std::size_t begin, std::size_t end, float* out) const;

  /// Calls `visit(first_row, count)` for the contiguous runs that make up rows [begin, end),
  /// in order; end <= published(). Any thread.
  void runs(std::size_t begin, std::size_t end,
            const std::function<void(const float* rows, std::size_t count)>& visit) const;

  /// Bytes of the chunks allocated.
  std::size_t bytes() const;

 private:
  std::size_t width_;
  std::size_t rows_per_chunk_;
  /// The chunk table; guarded by table_mutex_ when it grows (the owner) and when another
  /// thread reads it (runs()); the chunks themselves never move.
  std::vector<std::unique_ptr<float[]>> chunks_;
  mutable std::mutex table_mutex_;
  std::atomic<std::size_t> size_{0};
};

}  // namespace lidarpr::recognition
