#pragma once
/// \file
/// Re-ranking: candidates found by the descriptors (a coarse key) are re-scored by a
/// describer-specific distance, and the nearest under that distance is the match. Scan
/// Context (IROS 2018) works this way: ring keys find `candidates` candidates, the Scan
/// Context distance of the full matrices picks among them. evaluate() applies the reranker
/// that the banks' re-ranking data (DescriptorBank::rerank) name, in every regime, and the
/// metrics and thresholds are then on the re-ranked distance.

#include <cstddef>
#include <memory>

#include "bank/bank.h"

namespace lidarpr::eval {

class Reranker {
 public:
  virtual ~Reranker() = default;
  /// Coarse candidates to re-rank per query (the search fetches at least this many).
  virtual std::size_t candidates() const = 0;
  /// The distance of query-bank row `query` to database-bank row `candidate` (smaller is
  /// nearer). Thread-safe.
  virtual float distance(std::size_t query, std::size_t candidate) const = 0;
};

/// The reranker `queries` and `database` name (nullptr when they carry no re-ranking
/// data). Throws lidarpr::Error when only one of them does, when they name different
/// kinds or parameters, or when the kind is unknown.
std::unique_ptr<Reranker> make_reranker(const bank::DescriptorBank& queries,
                                        const bank::DescriptorBank& database);

}  // namespace lidarpr::eval
