#pragma once
/// \file
/// The replay engine of `lidarpr loop` and `loop calibrate`: a recorded sequence fed scan by
/// scan into a PlaceRecognizer as a sensor stream (time order, optionally at the recorded
/// rate), the pose estimates the ground truth degraded by seeded odometry drift
/// (recognition/odometry_drift.h), and each decision judged against the ground truth: was
/// there a revisit within the policy's temporal gates, is the candidate one. Optionally a
/// pose graph takes every scan and verified closure (LoopGraph), and a relocalizer locates
/// the session in a prior map first. No files are written here (loop_run_files.h does).

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "config/experiment_config.h"
#include "core/output_config.h"
#include "data/sequence.h"
#include "recognition/loop_config.h"
#include "recognition/place_map.h"
#include "recognition/place_recognizer.h"

namespace lidarpr::recognition {
class Relocalizer;
}

namespace lidarpr::experiment {

class LoopGraph;

/// What a replay reads of the experiment config (replay_settings() gathers it).
struct ReplaySettings {
  std::uint64_t seed = 1024;  ///< Seeds the drift and the injected closures, per sequence
  recognition::OdometryDriftConfig odometry;  ///< loop.odometry
  double positive_distance_m = 5.0;           ///< eval.positive_distance: a revisit is closer
  bool planar = false;                        ///< eval.planar: distances in x, y only
  int inject_false_closures = 0;              ///< pose_graph.inject_false_closures (with a graph)
  bool realtime = false;                      ///< Feed scans at their recorded rate
  ProgressMode progress = ProgressMode::kOff;
};

ReplaySettings replay_settings(const ExperimentConfig& config, bool realtime);

/// One replayed scan: the decision, the time to read it, and what the ground truth says.
struct ReplayRow {
  std::int64_t frame_id = 0;
  double timestamp_s = 0;  ///< The frame's, plus the replay's time offset
  double read_ms = 0;
  recognition::LoopDecision decision;      ///< The final one (a verification's, once delivered)
  double truth_distance_m = std::nan("");  ///< Between the query and its candidate (ground truth)
  bool revisit_exists = false;             ///< An entry within the temporal gates is a true revisit
  bool correct = false;                    ///< The candidate is a true revisit
  Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();  ///< The odometry's pose
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();     ///< The ground truth's
  double optimize_ms = 0;  ///< Pose-graph optimisations run while this scan was the latest
  /// Relocalising: the scan was handed to the recognizer in the map's frame (located).
  bool handed_in_map_frame = false;
};

/// A measured relative pose is wrong when it is off the ground truth's by more than these
/// (a registration onto a look-alike, or an injected closure).
inline constexpr double kWrongTranslationM = 1.0, kWrongRotationDeg = 2.0;

/// Whether the measured T_candidate_query is off the truth's by more than kWrong*.
bool wrong_relative_pose(const Eigen::Isometry3d& T_world_candidate,
                         const Eigen::Isometry3d& T_world_query,
                         const Eigen::Isometry3d& measured_T_candidate_query);

/// Whether the closure of entry `query` onto entry `candidate` measured wrong; by position
/// (farther apart than `positive_distance_m`) when either entry's full truth is unknown.
bool wrong_closure(const recognition::EntryTruth& truth, std::int64_t candidate, std::int64_t query,
                   const Eigen::Isometry3d& measured, double positive_distance_m);

/// Ground-truth distance of two positions (planar: x, y only).
double truth_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool planar);

/// The sequence `name` of config's dataset, which must be listed in dataset.sequences and have
/// poses (the replay's estimates and truth come from them).
std::unique_ptr<data::Sequence> open_replayed(const ExperimentConfig& config,
                                              const std::string& name);

/// Loads the map `map` (a saved map or an exported bank; nothing when empty) into the
/// recognizer, fills `truth` with its entries' ground truth (NaN positions where unknown) and
/// returns the time offset that puts the replay after its last entry and the temporal
/// exclusion, so that every entry is a candidate.
double load_map(const std::filesystem::path& map, const recognition::LoopPolicy& policy,
                recognition::PlaceRecognizer& recognizer, recognition::EntryTruth& truth);

/// Replays `sequence` into `recognizer`, stamps shifted by `time_offset` [s]. `truth` holds
/// the ground truth of every map entry in id order (a loaded map's first) and grows with the
/// replay. With `graph`, each scan becomes a node (its id the entry's) and each verified
/// closure a loop edge, optimised when it arrives; a loaded map's entries are its fixed
/// nodes. With `relocalizer`, the pose estimates are in the session's own frame (starting at
/// the identity) and the relocalizer hands them to the recognizer in the map's once located.
/// Returns one row per scan, with every verification delivered.
std::vector<ReplayRow> replay(const ReplaySettings& settings, const data::Sequence& sequence,
                              recognition::PlaceRecognizer& recognizer,
                              recognition::EntryTruth& truth, double time_offset,
                              LoopGraph* graph = nullptr,
                              recognition::Relocalizer* relocalizer = nullptr);

}  // namespace lidarpr::experiment
