#pragma once
/// \file
/// Online place recognition for a SLAM system: scans come in one by one with a pose estimate
/// (odometry) and a timestamp; each is described, compared with the places seen so far under
/// the loop-closure policy (loop_config.h), accepted or rejected as a loop closure,
/// optionally verified geometrically, and added to the map. No YAML, no command line, no run
/// folder: a robot's process builds it from option structs (or an experiment config through
/// recognizer_factory::make_recognizer) and calls it.
///
///   recognition::PlaceRecognizer recognizer(
///       std::make_unique<recognition::ModelScanDescriber>(options), policy);
///   recognizer.set_on_verified([&](const LoopDecision& verified) {   // worker thread
///     if (verified.accepted) add_loop_edge(verified.id, verified.candidate->id,
///                                          verified.verification->T_candidate_query);
///   });
///   for (each scan) {
///     const auto decision = recognizer.process(scan, T_world_sensor, stamp_s);
///     if (decision.accepted) add_loop_edge(...);   // decided without verification
///     // decision.pending: a candidate is being verified; on_verified gets the verdict
///   }
///   recognizer.wait_verified();
///   recognizer.save("map/");   // a descriptor bank; load() it in the next session
///
/// Verification (policy.verification) runs in a worker thread by default, so process()
/// costs the description and the search only: the decision comes back pending, and the
/// verified one (same id) is delivered when ready, to the callback of set_on_verified() or,
/// without one, to take_verified() (a poll). With verification.asynchronous false,
/// process() verifies before it returns. The worker's queue is bounded
/// (verification.queue_capacity): a candidate arriving when it is full is rejected
/// unverified, and that decision is final at once.
///
/// Thread safety: every method may be called from any thread. Calls that change the map
/// (add, process, load) run one at a time; query() and the accessors run concurrently with
/// each other. describe() calls are serialised (the model is not re-entrant). The
/// on_verified callback runs on the worker thread, one call at a time, with no lock held; it
/// may call any method but wait_verified() and load(), and must not destroy the recognizer.
/// A verification queued while a load() replaces the map (and every id with it) is delivered
/// rejected, its reason saying so.
///
/// Errors: every bad input (an empty scan, a non-finite pose, a timestamp before the last
/// entry's, a descriptor of the wrong size, not finite, all zeros or not of unit norm, a map
/// of another model, process() without an acceptance threshold) throws lidarpr::Error naming what
/// was wrong, and leaves the recognizer as it was.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "data/scan.h"
#include "recognition/accept_rule.h"
#include "recognition/candidate.h"
#include "recognition/geometric_verification.h"
#include "recognition/loop_config.h"
#include "recognition/place_map.h"
#include "recognition/scan_describer.h"

namespace lidarpr::recognition {

/// Where and when the query was taken.
struct QueryContext {
  double timestamp_s = 0;
  std::optional<Eigen::Isometry3d> T_world_sensor;  ///< Pose estimate; none: radius gate off
};

/// What process() decided for one scan.
struct LoopDecision {
  std::int64_t id = -1;  ///< The id the scan got in the map
  bool accepted = false;
  /// The best candidate, also when it was rejected; after verification the one that passed
  /// (the best that was tried when none did).
  std::optional<Candidate> candidate;
  std::optional<VerificationResult> verification;  ///< Of `candidate`, when it was verified
  int registrations = 0;  ///< Registrations the verification ran (over candidates and guesses)
  std::string reason;     ///< Why it was not accepted (empty when accepted)
  /// The candidate waits for verification in the worker: not accepted for now; the verified
  /// decision (same id, pending false) is delivered later.
  bool pending = false;
  StageTimes times;
  double process_ms = 0;  ///< Wall time of the process() call [ms]
  /// From the start of process() until the decision was final [ms]: process_ms, or for a
  /// verified decision of the worker the time until its delivery.
  double decided_ms = 0;
};

class PlaceRecognizer {
 public:
  /// Throws lidarpr::Error for a bad policy (negative times or radii, top_k < 1) or index.
  PlaceRecognizer(std::unique_ptr<ScanDescriber> describer, LoopPolicy policy,
                  MapIndexConfig index = {});
  ~PlaceRecognizer();
  PlaceRecognizer(const PlaceRecognizer&) = delete;
  PlaceRecognizer& operator=(const PlaceRecognizer&) = delete;

  const DescriberIdentity& describer() const;
  LoopPolicy policy() const;
  void set_policy(const LoopPolicy& policy);
  std::size_t size() const;
  /// A copy of entry `id` (throws for an unknown id).
  MapEntry entry(std::int64_t id) const;

  /// The scan's L2-normalised descriptor (describer().dimension floats).
  std::vector<float> describe(const data::Scan& scan, StageTimes* times = nullptr);

  /// Adds a scan (described here; its cloud kept when the policy verifies) or a descriptor
  /// computed elsewhere (`scan` optional: without it the entry cannot be verified against;
  /// refused for a re-ranking describer, whose places need their rows; refused when it is
  /// not finite, all zeros or not of unit L2 norm within 1e-3, as describe() gives them).
  /// Returns the entry's id. `frame_id` defaults to the id.
  std::int64_t add(const data::Scan& scan, const std::optional<Eigen::Isometry3d>& T_world_sensor,
                   double timestamp_s, std::optional<std::int64_t> frame_id = std::nullopt);
  std::int64_t add(const std::vector<float>& descriptor,
                   const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                   std::optional<std::int64_t> frame_id = std::nullopt,
                   const data::Scan* scan = nullptr);

  /// The policy's candidates for `descriptor` taken at `context` (temporal exclusion,
  /// window, radius gate), nearest first, at most top_k. The descriptor is refused as add()
  /// refuses it (a re-ranking describer's key need not have unit norm). With `policy`, that policy
  /// instead of the recognizer's. By the descriptors' distance alone: a re-ranking describer's
  /// candidates are re-ranked (and get its yaw) in process(), which has the scan's row.
  std::vector<Candidate> query(const std::vector<float>& descriptor,
                               const QueryContext& context) const;
  std::vector<Candidate> query(const std::vector<float>& descriptor, const QueryContext& context,
                               const LoopPolicy& policy) const;

  /// Describes the scan, queries the map, accepts the best candidate when its distance is
  /// below policy.threshold (and it passes verification when the policy verifies: pending
  /// when verified asynchronously), then adds the scan to the map. Throws for a policy
  /// without a threshold.
  LoopDecision process(const data::Scan& scan,
                       const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                       std::optional<std::int64_t> frame_id = std::nullopt);

  /// The verified decisions delivered since the last call, in the order verified; none
  /// while a callback is set (it receives them instead).
  std::vector<LoopDecision> take_verified();
  /// Has each verified decision delivered to `callback` on the worker thread from now on
  /// (an empty function: back to take_verified()). Returns once the previous callback is no
  /// longer running (unless called from it). An exception it throws is logged.
  void set_on_verified(std::function<void(const LoopDecision&)> callback);
  /// Blocks until every verification queued so far has been delivered.
  void wait_verified();
  /// Verifications queued or running.
  std::size_t pending_verifications() const;

  /// Writes the map to `dir` (a descriptor bank plus the map's extras, place_map.h);
  /// `extra(folder)` may add files of the caller's before the folder is swapped in.
  void save(const std::filesystem::path& dir,
            const std::function<void(const std::filesystem::path&)>& extra = {}) const;
  /// Replaces the pose estimates of entries first .. first + poses.size() - 1: a session's,
  /// once it is known where they lie in the map's frame (relocalizer.h), or a trajectory a
  /// pose graph corrected. The radius gate uses them from the next query on. Throws
  /// lidarpr::Error for unknown ids or a pose that is not finite, the map unchanged.
  void set_poses(std::int64_t first, const std::vector<Eigen::Isometry3d>& poses);

  /// Replaces the map with the one in `dir` (saved by save(), or a bank of `lidarpr
  /// export` made with the same model and settings), after the queued verifications are
  /// delivered. Later ids continue after its last.
  void load(const std::filesystem::path& dir);

 private:
  class Impl;  ///< The map, its locks, the describer and the verification worker
  std::unique_ptr<Impl> impl_;
};

/// Throws lidarpr::Error naming the key when `policy` is not usable.
void check_policy(const LoopPolicy& policy);

}  // namespace lidarpr::recognition
