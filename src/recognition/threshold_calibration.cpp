#include "recognition/threshold_calibration.h"

#include <algorithm>

#include "core/error.h"

namespace lidarpr::recognition {

double ClosureCounts::precision() const {
  const std::size_t accepted = true_positives + false_positives;
  return accepted == 0 ? 1.0 : static_cast<double>(true_positives) / static_cast<double>(accepted);
}

double ClosureCounts::recall() const {
  const std::size_t relevant = true_positives + false_negatives;
  return relevant == 0 ? 1.0 : static_cast<double>(true_positives) / static_cast<double>(relevant);
}

double ClosureCounts::f1() const {
  const double p = precision(), r = recall();
  return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
}

ClosureCounts count_closures(const std::vector<CalibrationSample>& samples, double threshold) {
  ClosureCounts counts;
  for (const auto& s : samples) {
    const bool accepted = s.has_candidate && s.distance < threshold;
    if (accepted && s.correct) {
      ++counts.true_positives;
    } else if (accepted) {
      ++counts.false_positives;
    } else if (s.revisit_exists) {
      ++counts.false_negatives;
    } else {
      ++counts.true_negatives;
    }
  }
  return counts;
}

Calibration calibrate_threshold(const std::vector<CalibrationSample>& samples,
                                const CalibrationConfig& config) {
  std::vector<float> distances;
  for (const auto& s : samples) {
    if (s.has_candidate) distances.push_back(s.distance);
  }
  if (distances.empty()) {
    fail(
        "threshold calibration: no query of the validation session had a candidate in the "
        "gates (is the session long enough to revisit a place after loop.policy."
        "exclude_recent_s?)");
  }
  std::sort(distances.begin(), distances.end());
  distances.erase(std::unique(distances.begin(), distances.end()), distances.end());
  // Below the smallest distance (accept none), between neighbours, above the largest.
  std::vector<double> thresholds = {distances.front() * 0.5};
  for (std::size_t i = 0; i + 1 < distances.size(); ++i) {
    thresholds.push_back(0.5 * (static_cast<double>(distances[i]) + distances[i + 1]));
  }
  thresholds.push_back(static_cast<double>(distances.back()) * 1.0001 + 1e-6);

  Calibration best;
  bool have = false;
  bool met = false;
  for (const double threshold : thresholds) {
    const ClosureCounts counts = count_closures(samples, threshold);
    bool better = false;
    if (config.target == CalibrationTarget::kMaxF1) {
      better = !have || counts.f1() > best.counts.f1();
    } else {
      const bool reaches = counts.precision() >= config.target_precision;
      if (reaches) {
        better = !met || counts.recall() > best.counts.recall();
        met = true;
      } else if (!met) {
        better = !have || counts.precision() > best.counts.precision();
      }
    }
    if (better) {
      best.threshold = threshold;
      best.counts = counts;
      have = true;
    }
  }
  best.target_met = config.target == CalibrationTarget::kMaxF1 || met;
  return best;
}

}  // namespace lidarpr::recognition
