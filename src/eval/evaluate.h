#pragma once
/// \file
/// One evaluation: choose database and queries for a regime, retrieve top-k, decide which
/// matches are true revisits and compute the metrics of both protocols.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "bank/bank.h"
#include "eval/eval_config.h"
#include "eval/metrics.h"

namespace lidarpr::eval {

/// One ground-truth pair: database frame `database_id` is a true revisit of query
/// `query_id` (pose distance < tau, in the query's database under the regime).
struct GroundTruthPair {
  std::int64_t query_id = 0;
  std::int64_t database_id = 0;
  double distance_m = 0;  ///< Pose distance [m]
};

struct EvaluationResult {
  Regime regime = Regime::kIntra;
  std::string sequence;           ///< Query sequence name
  std::string database_sequence;  ///< Database sequence name (inter), else = sequence
  std::string describer;
  std::size_t dimension = 0;        ///< Descriptor dimension D
  std::size_t database_size = 0;    ///< Frames that form the database (all frames for
                                    ///< time_window and map, where each query sees a part)
  double mean_database_size = 0;    ///< Database rows a query searched, averaged
  std::size_t skipped_queries = 0;  ///< Frames that had nothing to search (start of a window)
  std::size_t search_k = 0;         ///< k of the top-k search (max of R@k and R@1%)
  /// What the match distances are (thresholds accept d < t).
  std::string distance = "squared L2 between descriptors";
  double seconds = 0;                   ///< Wall time of retrieval and scoring [s]
  std::vector<std::size_t> query_rows;  ///< Query bank rows, parallel to `outcomes`
  std::vector<std::size_t> match_rows;  ///< Database bank rows of the top-1 (SIZE_MAX: none)
  std::vector<QueryOutcome> outcomes;
  Metrics metrics;
  /// Every ground-truth pair of the evaluated queries, sorted by (query_id, database_id).
  std::vector<GroundTruthPair> ground_truth;
  /// Regime parameters for metrics.json ("split" -> "3400", ...), in a stable order.
  std::vector<std::pair<std::string, std::string>> parameters;
};

/// Evaluates `queries` against `database` (nullptr: the query bank itself, required for
/// every regime but inter). Banks are L2-normalised in place when `config.normalize` and
/// their meta says they are not. Throws lidarpr::Error for unusable input (a split beyond
/// the sequence, unsorted timestamps for time-based regimes, dimensions that differ).
EvaluationResult evaluate(bank::DescriptorBank& queries, bank::DescriptorBank* database,
                          const EvalConfig& config);

}  // namespace lidarpr::eval
