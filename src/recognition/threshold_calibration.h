#pragma once
/// \file
/// Choosing the acceptance threshold of the loop-closure policy on a validation session,
/// under the loop_closure counting (every query counts): a query whose best candidate is
/// below the threshold is accepted, a true positive when the candidate is a true revisit
/// and a false positive otherwise; a rejected query with a true revisit in its gates is a
/// false negative.

#include <cstddef>
#include <vector>

#include "recognition/loop_config.h"

namespace lidarpr::recognition {

/// One query of the validation replay.
struct CalibrationSample {
  bool has_candidate = false;   ///< A candidate passed the gates
  float distance = 0;           ///< Its squared descriptor distance
  bool correct = false;         ///< The candidate is a true revisit (ground truth)
  bool revisit_exists = false;  ///< Some entry within the gates is a true revisit
};

/// Counts of one threshold.
struct ClosureCounts {
  std::size_t true_positives = 0, false_positives = 0, false_negatives = 0, true_negatives = 0;
  double precision() const;  ///< 1 when nothing is accepted
  double recall() const;     ///< 1 when there is nothing to find
  double f1() const;
};

/// Counts at `threshold` (accept distance < threshold).
ClosureCounts count_closures(const std::vector<CalibrationSample>& samples, double threshold);

struct Calibration {
  double threshold = 0;  ///< Accept distance < threshold
  ClosureCounts counts;
  bool target_met = true;  ///< kPrecision: some threshold reached the target precision
};

/// kPrecision: the threshold with the largest recall whose precision >= target_precision
/// (ties: the smallest threshold); when none reaches it, the most precise one, and
/// target_met = false. kMaxF1: the threshold of max-F1. Candidate thresholds lie halfway
/// between consecutive distinct distances, so the result does not sit on a sample.
/// Throws lidarpr::Error when no sample has a candidate.
Calibration calibrate_threshold(const std::vector<CalibrationSample>& samples,
                                const CalibrationConfig& config);

}  // namespace lidarpr::recognition
