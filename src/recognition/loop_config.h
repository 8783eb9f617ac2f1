#pragma once
/// \file
/// Settings of online place recognition (YAML section `loop`): the loop-closure policy
/// (which past places may close a loop with the current scan, and when a match is
/// accepted), the geometric verification of an accepted match, the map's index, and, for
/// `lidarpr loop` replays, the simulated odometry and the threshold calibration. Plain
/// structs with defaults; the YAML binding is config/schemas/loop_schema.h.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lidarpr::recognition {

enum class VerificationMethod {
  kNone,      ///< Accept on the descriptor distance alone
  kIcp,       ///< PCL IterativeClosestPoint (point to point)
  kGicp,      ///< PCL GeneralizedIterativeClosestPoint (plane to plane)
  kFastGicp,  ///< lidarpr's GICP (gicp.h): plane to plane, normals kept per place, no PCL
};

/// Geometric verification of an accepted candidate: the current scan is registered onto
/// the candidate's. It starts from the relative pose of the two pose estimates when both
/// exist and are trusted: the drift the policy allows since the candidate (drift_per_m
/// times the distance travelled) is within max_correspondence_m, the basin of the
/// registration. Otherwise (a long loop, no estimates) the translation is unknown: it starts
/// at zero translation with the describer's yaw (Scan Context's shift, a place model's
/// alignment with rerank.enabled) when it gives one,
/// else with the estimates' relative rotation, then, when that fails and the budget allows,
/// with no rotation either; without estimates (another session not yet located) and
/// without a yaw, with no rotation, then turned 180 degrees (a reverse revisit). After
/// registration, a query point is an inlier when a candidate point lies within inlier_distance_m;
/// overlap = inliers / query points, fitness = their mean squared distance. The closure is rejected
/// when the registration does not converge, the overlap is below min_overlap (another place: little
/// of the scan finds a match) or the fitness is above max_fitness (a loose fit).
struct VerificationConfig {
  VerificationMethod method = VerificationMethod::kNone;
  /// Clouds kept in the map for verification are voxel-downsampled to this [m] (memory:
  /// a 120k-point HDL-64E scan becomes about 10k points at 0.5 m); 0 keeps every point,
  /// else at least kMinVoxelSizeM (core/voxel_key.h: the grid's reach).
  double voxel_size_m = 0.5;
  /// Correspondences farther apart are ignored while registering [m]: the basin of
  /// convergence, which should exceed the error of the initial relative pose.
  double max_correspondence_m = 2.0;
  int max_iterations = 50;
  /// fast_gicp: each point's plane is fitted to this many nearest points of its cloud.
  int normal_neighbours = 20;
  /// fast_gicp, coarse to fine: before the registration at the kept clouds' resolution,
  /// registrations of the two clouds voxelled again at these sizes [m], coarsest first,
  /// each from the previous one's result, correspondences within 3 voxels (at least
  /// max_correspondence_m): a basin wide enough for a guess metres and tens of degrees
  /// off (docs/benchmarks.md, loop). Empty: one registration, as before.
  std::vector<double> coarse_voxels_m;
  double inlier_distance_m = 0.5;  ///< [m]
  double min_overlap = 0.5;        ///< Share of the query's points that are inliers
  double max_fitness = 0.1;        ///< Mean squared inlier distance [m^2]
  /// Verify in the recognizer's worker thread: process() returns at once with the decision
  /// pending, and the verified decision is delivered later (place_recognizer.h). false:
  /// process() verifies before it returns.
  bool asynchronous = true;
  /// Verifications waiting for the worker at most. A candidate arriving when that many wait
  /// is rejected unverified at once (reason "verification queue full"): the scans of one
  /// revisit come in runs, so a later scan of the run gets its turn, and the delay of a
  /// delivered decision stays bounded by about queue_capacity verifications.
  int queue_capacity = 8;
  /// Candidates below the threshold verified in turn, nearest first, until one passes: a
  /// revisit whose best match is a look-alike can still close with its second.
  int max_candidates = 3;
  /// Registrations one scan may cost at most (over its candidates and initial guesses): the
  /// budget that bounds a verification's time.
  int max_registrations = 4;
  /// A scan without a pose estimate (a session not yet located in a prior map) whose
  /// nearest candidate carries the describer's yaw (Scan Context, a re-ranked model): at
  /// most this many registrations, each candidate from its yaw, nearest first (the yaw
  /// is the guess a describer without one lacks: no second heading to try). 0: as
  /// max_registrations.
  int max_registrations_from_yaw = 1;
};

/// The largest acceptance threshold that means something: squared L2 distances between
/// L2-normalised descriptors lie in [0, 4], so a threshold above 4 accepts every candidate
/// whatever its descriptor; the 1e-3 is float rounding (the calibrator's accept-all
/// threshold sits just above the largest distance it saw).
inline constexpr double kMaxAcceptanceThreshold = 4.0 + 1e-3;

/// Which past entries may close a loop with the current scan, and when one does. The paper's
/// time-window regime ("the navigation algorithm searches for loop closure only within past
/// measures and within a certain uncertainty radius of past entries") made operational.
struct LoopPolicy {
  /// Temporal exclusion: entries stamped later than t - exclude_recent_s are never
  /// candidates (the recent trajectory is not a revisit) [s].
  double exclude_recent_s = 30.0;
  int exclude_recent_entries = 0;  ///< ... nor the last N entries (0 = off)
  /// Only entries stamped within the last window_s seconds are searched [s]; 0 = all.
  double window_s = 0.0;
  /// Uncertainty radius around the current pose estimate: a candidate's pose estimate must
  /// lie within radius_m + drift_per_m * (distance travelled since that candidate). Off
  /// when false, and for a query without a pose estimate.
  bool radius_gate = true;
  double radius_m = 10.0;    ///< [m]
  double drift_per_m = 0.0;  ///< Radius growth per metre travelled since the candidate
  int top_k = 5;             ///< Candidates returned by a query
  /// A candidate is accepted when its descriptor distance (squared L2 between L2-normalised
  /// descriptors, in [0, 4], as FAISS and the evaluator report it) is below this. Unset:
  /// `lidarpr loop` reads it from the calibration file; a PlaceRecognizer refuses process().
  std::optional<double> threshold;
  VerificationConfig verification;
};

/// The map's search index.
struct MapIndexConfig {
  /// FAISS index_factory string: "Flat" (exact, the default), an approximate index that
  /// needs no training ("HNSW32", ...) or an IVF ("IVF1024,Flat": trained by the map as it
  /// grows, see place_map.h); searched with the policy's gates as an ID selector.
  std::string factory = "Flat";
  /// An IVF's (re)trainings run in a thread of their own, on a snapshot of the map, and
  /// the trained index replaces the old one at a later add() (which never waits for it);
  /// false: inside the add() that reaches the training size (seconds at 1M entries), so
  /// that a replay's every search, not only its final map, repeats run after run.
  bool background_training = true;
};

/// Simulated odometry for replays: pose estimates are the ground truth degraded by a
/// seeded random walk, so the radius gate is exercised as on a robot.
/// Besides the random walk, a systematic part as real odometry has (a scale error from
/// the registration's bias, a heading that creeps one way): its error grows with the
/// distance, not with its square root.
struct OdometryDriftConfig {
  double translation_noise = 0.01;    ///< Std of the per-frame translation error / distance moved
  double yaw_noise_deg_per_m = 0.01;  ///< Std of the per-frame yaw error per metre moved [deg/m]
  double scale_error = 0.0;           ///< Each step's translation is scaled by 1 + this
  double yaw_bias_deg_per_m = 0.0;    ///< Yaw added per metre moved, always the same way [deg/m]
};

/// How `lidarpr loop calibrate` picks the acceptance threshold on a validation session.
enum class CalibrationTarget {
  kPrecision,  ///< The largest recall whose precision is >= target_precision
  kMaxF1,      ///< max-F1 of the loop_closure counting
};

struct CalibrationConfig {
  CalibrationTarget target = CalibrationTarget::kPrecision;
  double target_precision = 0.99;
};

/// Relocalisation of a session in a prior map that shares no frame with it (relocalizer.h).
struct RelocalizationConfig {
  /// `lidarpr loop --map`: the replayed session's pose estimates are in its own frame,
  /// starting at the identity (also --relocalize); false: in the map's.
  bool enabled = false;
  /// Verified matches to the prior map that must agree on the session's frame before it is
  /// adopted (1: the first one).
  int confirmations = 1;
  /// Two matches agree when the frames they give differ by at most this much [m], [deg].
  double agreement_m = 2.0;
  double agreement_deg = 3.0;
};

struct LoopConfig {
  LoopPolicy policy;
  MapIndexConfig index;
  OdometryDriftConfig odometry;
  CalibrationConfig calibration;
  RelocalizationConfig relocalization;
  /// Where `lidarpr loop calibrate` writes the threshold and `lidarpr loop` reads it when
  /// policy.threshold is unset; empty = <output.root>/<experiment>/loop_threshold.json.
  std::string threshold_file;
};

}  // namespace lidarpr::recognition
