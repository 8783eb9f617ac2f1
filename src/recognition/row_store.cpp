#include "recognition/row_store.h"

#include <algorithm>

#include "core/error.h"

namespace lidarpr::recognition {
namespace {

/// Bytes a chunk holds: small enough that allocating one costs nothing an add would notice,
/// large enough that an IVF is filled in batches its BLAS products run well on.
constexpr std::size_t kChunkBytes = std::size_t{256} << 10;

}  // namespace

RowStore::RowStore(std::size_t width)
    : width_(width),
      rows_per_chunk_(std::max<std::size_t>(1, kChunkBytes / (width * sizeof(float)))) {
  LIDARPR_CHECK(width >= 1, "a row store of rows of {} floats", width);
}

void RowStore::append(const float* row) {
  const std::size_t n = size();
  if (n % rows_per_chunk_ == 0) {
    // Not value-initialised: the rows are written before they are published.
    std::unique_ptr<float[]> chunk(new float[rows_per_chunk_ * width_]);
    std::lock_guard lock(table_mutex_);
    chunks_.push_back(std::move(chunk));
  }
  std::copy_n(row, width_, chunks_[n / rows_per_chunk_].get() + (n % rows_per_chunk_) * width_);
  size_.store(n + 1, std::memory_order_release);
}

void RowStore::append(const float* rows, std::size_t count) {
  for (std::size_t r = 0; r < count; ++r) append(rows + r * width_);
}

void RowStore::copy(std::size_t begin, std::size_t end, float* out) const {
  runs(begin, end,
       [&](const float* rows, std::size_t count) { out = std::copy_n(rows, count * width_, out); });
}

void RowStore::runs(std::size_t begin, std::size_t end,
                    const std::function<void(const float*, std::size_t)>& visit) const {
  LIDARPR_CHECK(begin <= end && end <= published(), "rows {} .. {} of {} published", begin, end,
                published());
  if (begin == end) return;
  std::vector<const float*> chunks;
  {
    std::lock_guard lock(table_mutex_);
    for (std::size_t c = begin / rows_per_chunk_; c <= (end - 1) / rows_per_chunk_; ++c) {
      chunks.push_back(chunks_[c].get());
    }
  }
  std::size_t i = begin;
  for (const float* chunk : chunks) {
    const std::size_t offset = i % rows_per_chunk_;
    const std::size_t count = std::min(rows_per_chunk_ - offset, end - i);
    visit(chunk + offset * width_, count);
    i += count;
  }
}

std::size_t RowStore::bytes() const {
  return chunks_.size() * rows_per_chunk_ * width_ * sizeof(float);
}

}  // namespace lidarpr::recognition
