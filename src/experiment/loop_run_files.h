#pragma once
/// \file
/// What a replay (`lidarpr loop`) writes into its run folder and prints, from its rows:
/// loops.csv and latency.csv (one row per scan), metrics.json (counts, precision / recall,
/// per-stage latency percentiles, the pose graph's and the relocalisation's sections), the
/// trajectories of an optimised replay (KITTI and TUM), trajectory.png, and the summary
/// lines. The layout of each file is docs/loop.md's.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "experiment/loop_replay.h"
#include "experiment/loop_replay_engine.h"

namespace lidarpr::recognition {
class Relocalizer;
}

namespace lidarpr::experiment {

class LoopGraph;

/// Percentiles (nearest rank), maximum and mean of `values` [ms]; zeros when empty.
LatencySummary summarize(std::vector<double> values);

/// The summary of a replay's `rows`: closure counts (an accepted candidate is a true positive
/// when it is a true revisit; a rejected scan a false negative when a revisit existed), the
/// latencies, the rejections for a full verification queue.
LoopReplaySummary summarize_replay(const std::vector<ReplayRow>& rows, double threshold,
                                   double seconds);

/// loops.csv and latency.csv.
void write_rows(const std::filesystem::path& run_dir, const std::vector<ReplayRow>& rows);

/// metrics.json without its pose_graph and relocalization sections.
nlohmann::json replay_metrics(const std::string& sequence_id, const std::vector<ReplayRow>& rows,
                              const LoopReplaySummary& summary, std::size_t loaded_entries,
                              const recognition::PlaceRecognizer& recognizer,
                              const ReplaySettings& settings);

/// metrics.json's latency.total_with_optimization: each scan's total plus the pose-graph
/// optimisations run at it.
nlohmann::json latency_with_optimization_json(const std::vector<ReplayRow>& rows);

/// Writes the trajectories of an optimised replay (poses_{ground_truth,odometry,optimized}
/// _kitti.txt, poses_{odometry,optimized}_tum.txt) and returns metrics.json's pose_graph
/// section: both trajectories' errors and what the graph kept; the aligned ATEs go into
/// `summary`. `relocalized`: the session was located in a prior map, its trajectory in the
/// map's frame (an ATE without alignment as well).
nlohmann::json write_trajectories(const ReplaySettings& settings,
                                  const std::vector<ReplayRow>& rows, const LoopGraph& graph,
                                  const recognition::EntryTruth& entry_truth, bool relocalized,
                                  const std::filesystem::path& run_dir, LoopReplaySummary& summary);

/// metrics.json's relocalization section: the replay's scans matched to the prior map
/// (entries below `first_id`), right or wrong by the relative pose they registered, and where
/// the session was located (`confirmations`: loop.relocalization.confirmations).
nlohmann::json relocalization_json(const ReplaySettings& settings, int confirmations,
                                   const std::vector<ReplayRow>& rows,
                                   const recognition::EntryTruth& truth, std::int64_t first_id,
                                   const recognition::Relocalizer& relocalizer);

/// trajectory.png: the ground truth with the accepted closures; with `graph` also the
/// odometry and the optimised trajectory (a relocalising session's odometry shown from its
/// first pose put on the truth's). `truth` holds the loaded map's `loaded` entries first.
void plot_replay(const std::filesystem::path& png, const std::string& sequence_id,
                 const std::vector<ReplayRow>& rows, const recognition::EntryTruth& truth,
                 std::size_t loaded, const LoopGraph* graph, bool relocalizing);

/// The summary lines `lidarpr loop` prints (closures, precision, recall, latency; the ATEs
/// when optimised; where the session was located when relocalising, from `metrics`).
std::string summary_text(const std::string& sequence_id, const LoopReplaySummary& summary,
                         const recognition::VerificationConfig& verification,
                         const nlohmann::json& metrics, std::size_t closures_in_graph);

}  // namespace lidarpr::experiment
