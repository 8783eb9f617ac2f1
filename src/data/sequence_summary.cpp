#include "data/sequence_summary.h"

#include <algorithm>
#include <limits>

#include "core/error.h"
#include "data/ground_truth.h"

namespace lidarpr::data {

SequenceSummary summarise_sequence(const Sequence& sequence, const RevisitCriteria& criteria,
                                   std::size_t sample_scans) {
  SequenceSummary s;
  s.id = sequence.id();
  s.report = sequence.report();
  s.frames = sequence.size();
  s.has_poses = sequence.has_poses();
  if (sequence.empty()) return s;
  s.first_time_s = sequence.frame(0).timestamp_s;
  s.last_time_s = sequence.frame(sequence.size() - 1).timestamp_s;
  if (s.has_poses) {
    s.trajectory_length_m = trajectory_length(sequence);
    const FrameSet frames = frame_set_of(sequence);
    s.queries_with_revisit = count_with_positives(find_positives(frames, frames, criteria, true));
  }
  const std::size_t samples = std::min(sample_scans, sequence.size());
  std::size_t total = 0;
  s.min_points = std::numeric_limits<std::size_t>::max();
  for (std::size_t k = 0; k < samples; ++k) {
    // Evenly spread: first, ..., last.
    const std::size_t i = samples == 1 ? 0 : k * (sequence.size() - 1) / (samples - 1);
    const Scan scan = sequence.load_scan(i);
    total += scan.size();
    s.min_points = std::min(s.min_points, scan.size());
    s.max_points = std::max(s.max_points, scan.size());
    s.scans_have_ring = s.scans_have_ring || scan.has_ring();
    s.scans_have_time = s.scans_have_time || scan.has_time();
  }
  s.sampled_scans = samples;
  if (samples == 0) s.min_points = 0;
  s.mean_points = samples > 0 ? static_cast<double>(total) / static_cast<double>(samples) : 0.0;
  return s;
}

CheckResult check_sequence(const Sequence& sequence, const std::function<void()>& on_frame) {
  CheckResult result;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const FrameInfo& frame = sequence.frame(i);
    ScanReadStats stats;
    try {
      sequence.load_scan(i, &stats);
      if (stats.dropped_non_finite > 0) {
        ++result.files_with_non_finite;
        result.dropped_non_finite += stats.dropped_non_finite;
      }
    } catch (const Error& error) {
      result.problems.push_back({frame.frame_id, frame.scan_path, error.message()});
    }
    ++result.checked;
    if (on_frame) on_frame();
  }
  return result;
}

}  // namespace lidarpr::data
