#pragma once
/// \file
/// A sequence replayed as a sensor stream through the recognizer its config describes
/// (recognizer_factory; `lidarpr loop`): scans one by one in time order,
/// pose estimates from the ground truth degraded by seeded odometry drift, each scan
/// processed by the recognizer and its decision judged against the ground truth
/// (loop_replay_engine.h), the run folder's files written (loop_run_files.h). The
/// calibration (`lidarpr loop calibrate`, loop_calibration.h) replays a validation session the
/// same way and picks the acceptance threshold.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "config/experiment_config.h"
#include "recognition/threshold_calibration.h"

namespace lidarpr::experiment {

struct LoopReplayOptions {
  std::string sequence;              ///< A name of dataset.sequences
  std::filesystem::path checkpoint;  ///< Empty = the untrained model
  std::filesystem::path map;         ///< Load this map first (a saved map or an exported bank)
  bool save_map = false;             ///< Write the map to <run folder>/map at the end
  bool realtime = false;             ///< Feed scans at their recorded rate
  /// Build and optimise the pose graph of the replay (also pose_graph.optimize): the
  /// odometry-only and optimised trajectories and their errors against the ground truth.
  bool optimize = false;
  /// The session's pose estimates are in its own frame, not the map's (also
  /// loop.relocalization.enabled): located in `map` by its first verified match
  /// (recognition/relocalizer.h); metrics.json gets a relocalization section.
  bool relocalize = false;
};

/// Percentiles of one stage's time per scan [ms].
struct LatencySummary {
  double p50 = 0, p95 = 0, p99 = 0, max = 0, mean = 0;
};

struct LoopReplaySummary {
  std::size_t scans = 0;
  recognition::ClosureCounts counts;
  double threshold = 0;
  LatencySummary total;         ///< Reading the scan and process(): what the sensor's thread waits
  LatencySummary decided;       ///< Reading the scan until the decision is final, every scan
  LatencySummary verdict;       ///< The same over the scans whose candidate was verified
  double scans_per_second = 0;  ///< Sustained over the replay (wall time)
  /// Candidates rejected unverified because the verification queue was full: a figure of
  /// the machine's load as much as of the replay (docs/loop.md)
  std::size_t rejected_queue_full = 0;
  /// With optimisation: the ATE [m] after SE(3) alignment of odometry alone and optimised.
  std::optional<double> odometry_ate_m, optimized_ate_m;
};

/// Replays `options.sequence` into `run_dir`: loops.csv, latency.csv, metrics.json,
/// trajectory.png, and map/ with `save_map` (with the pose graph in map/pose_graph when
/// optimised); with optimisation also the trajectories
/// (poses_{ground_truth,odometry,optimized}_kitti.txt, poses_{odometry,optimized}_tum.txt)
/// and their errors in metrics.json (pose_graph); with `relocalize` the relocalisation's
/// figures (metrics.json relocalization). Prints a summary.
LoopReplaySummary replay_loop(const ExperimentConfig& config, const LoopReplayOptions& options,
                              const std::filesystem::path& run_dir);

}  // namespace lidarpr::experiment
