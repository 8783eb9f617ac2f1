#include "train/validation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace lidarpr::train {

TrainSplit split_frames(std::size_t total, double fraction) {
  TrainSplit split;
  split.total = total;
  const auto held = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(total)));
  split.pool = total - std::min(held, total);
  return split;
}

std::size_t ValidationTargets::with_positive() const {
  return static_cast<std::size_t>(
      std::count_if(positives.begin(), positives.end(), [](const auto& p) { return !p.empty(); }));
}

ValidationTargets validation_targets(const data::FrameSet& queries, const data::FrameSet& database,
                                     double tau_m, bool planar, int exclude_frames) {
  const data::PositionIndex index(database.positions, planar);
  ValidationTargets targets;
  targets.candidates_excluded.resize(queries.size());
  targets.positives.resize(queries.size());
  for (std::size_t q = 0; q < queries.size(); ++q) {
    for (std::size_t row = 0; row < database.size(); ++row) {
      if (std::llabs(database.frame_ids[row] - queries.frame_ids[q]) <= exclude_frames) {
        targets.candidates_excluded[q].push_back(row);
      }
    }
    for (std::size_t row : index.within(queries.positions[q], tau_m)) {
      if (!std::binary_search(targets.candidates_excluded[q].begin(),
                              targets.candidates_excluded[q].end(), row)) {
        targets.positives[q].push_back(row);
      }
    }
  }
  return targets;
}

double recall_at_1(const MatrixView& queries, const MatrixView& database,
                   const ValidationTargets& targets) {
  LIDARPR_CHECK(queries.rows == targets.positives.size(), "{} query rows, {} targets", queries.rows,
                targets.positives.size());
  LIDARPR_CHECK(queries.dim == database.dim, "query dim {} vs database dim {}", queries.dim,
                database.dim);
  std::size_t counted = 0;
  std::size_t correct = 0;
  for (std::size_t q = 0; q < queries.rows; ++q) {
    if (targets.positives[q].empty()) continue;
    ++counted;
    const auto& excluded = targets.candidates_excluded[q];
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_row = database.rows;
    for (std::size_t row = 0; row < database.rows; ++row) {
      if (std::binary_search(excluded.begin(), excluded.end(), row)) continue;
      const double d = descriptor_distance(queries.row(q), database.row(row), queries.dim);
      if (d < best) {
        best = d;
        best_row = row;
      }
    }
    const auto& positives = targets.positives[q];
    if (std::binary_search(positives.begin(), positives.end(), best_row)) ++correct;
  }
  if (counted == 0) return -1.0;
  return static_cast<double>(correct) / static_cast<double>(counted);
}

}  // namespace lidarpr::train
