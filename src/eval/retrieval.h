#pragma once
/// \file
/// Top-k nearest-neighbour search of descriptors: a FAISS index for whole-database
/// queries (exact IndexFlatL2 by default, any index_factory string otherwise) and an exact
/// blocked search where each query may only see some database rows (the time-window and
/// leave-one-out regimes), which needs no index rebuilt per query.
///
/// Distances are squared L2, as FAISS reports them; for L2-normalised descriptors they lie
/// in [0, 4].

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/matrix_view.h"

namespace faiss {
struct Index;
}

namespace lidarpr::eval {

/// Top-k result, [queries, k] row-major, best first. Slots without a candidate hold
/// label -1 and distance +inf.
struct Neighbours {
  std::size_t queries = 0;
  std::size_t k = 0;
  std::vector<std::int64_t> labels;
  std::vector<float> distances;  ///< Squared L2

  Neighbours() = default;
  Neighbours(std::size_t queries_, std::size_t k_);

  std::int64_t label(std::size_t query, std::size_t rank) const { return labels[query * k + rank]; }
  float distance(std::size_t query, std::size_t rank) const { return distances[query * k + rank]; }
};

/// Builds and fills a FAISS index over `database` from an index_factory string ("Flat" is
/// exact IndexFlatL2). Trainable indexes are trained on the database itself. Throws
/// lidarpr::Error naming the string when FAISS rejects it.
std::unique_ptr<faiss::Index> build_index(const MatrixView& database, const std::string& factory);

/// Top-k search of every query row in `index` (in batches, bounded memory).
Neighbours search_index(const faiss::Index& index, const MatrixView& queries, std::size_t k);

/// The database rows one query may see: [begin[0], end[0]) and [begin[1], end[1]).
struct RowRanges {
  std::size_t begin[2] = {0, 0};
  std::size_t end[2] = {0, 0};

  static RowRanges one(std::size_t b, std::size_t e) { return {{b, 0}, {e, 0}}; }
  /// Everything in [0, rows) but [b, e).
  static RowRanges all_but(std::size_t rows, std::size_t b, std::size_t e) {
    return {{0, e}, {b, rows}};
  }
  std::size_t size() const;
  bool contains(std::size_t row) const {
    return (row >= begin[0] && row < end[0]) || (row >= begin[1] && row < end[1]);
  }
};

/// Exact top-k where query i only sees database rows allowed[i]. Queries are processed in
/// blocks and distances computed by BLAS over the union of a block's ranges, so it is
/// fast when neighbouring queries have neighbouring ranges (time-sorted frames).
Neighbours search_ranges(const MatrixView& database, const MatrixView& queries,
                         const std::vector<RowRanges>& allowed, std::size_t k);

}  // namespace lidarpr::eval
