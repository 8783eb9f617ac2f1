#pragma once
/// \file
/// What `lidarpr dataset info` and `lidarpr dataset check` report about a sequence.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "data/revisit_criteria.h"
#include "data/sequence.h"

namespace lidarpr::data {

struct SequenceSummary {
  std::string id;
  OpenReport report;
  std::size_t frames = 0;  ///< After selection
  double first_time_s = 0;
  double last_time_s = 0;
  bool has_poses = false;
  double trajectory_length_m = 0;  ///< Along the selected frames
  std::size_t sampled_scans = 0;   ///< Scans read for the point counts
  std::size_t min_points = 0, max_points = 0;
  double mean_points = 0;
  bool scans_have_ring = false, scans_have_time = false;
  /// Frames with a revisit: another frame of the sequence within criteria.distance_m,
  /// outside the temporal exclusion (0 without poses).
  std::size_t queries_with_revisit = 0;
};

/// Summarises `sequence`, reading `sample_scans` scans spread evenly over it.
SequenceSummary summarise_sequence(const Sequence& sequence, const RevisitCriteria& criteria,
                                   std::size_t sample_scans = 8);

struct FileProblem {
  std::int64_t frame_id = 0;
  std::filesystem::path file;
  std::string message;
};

struct CheckResult {
  std::size_t checked = 0;
  std::vector<FileProblem> problems;      ///< Every unreadable or invalid scan, in frame order
  std::size_t files_with_non_finite = 0;  ///< Readable scans that held NaN/Inf points
  std::size_t dropped_non_finite = 0;     ///< NaN/Inf points over all scans
};

/// Reads every scan of `sequence` and collects every problem (it does not stop at the
/// first). `on_frame` is called after each frame (progress).
CheckResult check_sequence(const Sequence& sequence, const std::function<void()>& on_frame = {});

}  // namespace lidarpr::data
