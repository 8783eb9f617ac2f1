#pragma once
/// \file
/// Online place recognition for a SLAM system: scans come in one by one with a pose estimate
/// (odometry) and a timestamp; each is described, compared with the places seen so far under
/// the loop-closure policy (loop_config.h), accepted or rejected as a loop closure,
/// optionally verified geometrically, and added to the map. No YAML, no command line, no run
/// folder: a robot's process builds it from option structs (or an experiment config through
/// experiment::make_recognizer) and calls it.
///
///   recognition::PlaceRecognizer recognizer(
///       std::make_unique<recognition::ModelScanDescriber>(options), policy);
///   for (each scan) {
///     const auto decision = recognizer.process(scan, T_world_sensor, stamp_s);
///     if (decision.accepted) add_loop_edge(decision.id, decision.candidate->id,
///                                          decision.verification->T_candidate_query);
///   }
///   recognizer.save("map/");   // a descriptor bank; load() it in the next session
///
/// Thread safety: every method may be called from any thread. Calls that change the map
/// (add, process, load) run one at a time; query() and the accessors run concurrently with
/// each other. describe() calls are serialised (the model is not re-entrant).
///
/// Errors: every bad input (an empty scan, a non-finite pose, a timestamp before the last
/// entry's, a descriptor of the wrong size, a map of another model, process() without an
/// acceptance threshold) throws lidarpr::Error naming what was wrong, and leaves the
/// recognizer as it was.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <vector>

#include "data/scan.h"
#include "recognition/geometric_verification.h"
#include "recognition/loop_config.h"
#include "recognition/place_map.h"
#include "recognition/scan_describer.h"

namespace lidarpr::recognition {

/// One candidate of a query: a map entry that passed the policy's gates.
struct Candidate {
  std::int64_t id = -1;
  std::int64_t frame_id = 0;
  float descriptor_distance = 0;  ///< Squared L2 between L2-normalised descriptors, [0, 4]
  /// Distance between the query's and the entry's pose estimates [m]; NaN when one is missing.
  double pose_distance_m = 0;
  /// The uncertainty radius the entry had to fall within [m]; NaN when the gate was off.
  double gate_radius_m = 0;
};

/// Where and when the query was taken.
struct QueryContext {
  double timestamp_s = 0;
  std::optional<Eigen::Isometry3d> T_world_sensor;  ///< Pose estimate; none: radius gate off
};

/// What process() decided for one scan.
struct LoopDecision {
  std::int64_t id = -1;  ///< The id the scan got in the map
  bool accepted = false;
  std::optional<Candidate> candidate;  ///< The best candidate, also when it was rejected
  std::optional<VerificationResult> verification;  ///< When the candidate was verified
  std::string reason;  ///< Why it was not accepted (empty when accepted)
  StageTimes times;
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
  /// computed elsewhere (`scan` optional: without it the entry cannot be verified against).
  /// Returns the entry's id. `frame_id` defaults to the id.
  std::int64_t add(const data::Scan& scan, const std::optional<Eigen::Isometry3d>& T_world_sensor,
                   double timestamp_s, std::optional<std::int64_t> frame_id = std::nullopt);
  std::int64_t add(const std::vector<float>& descriptor,
                   const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                   std::optional<std::int64_t> frame_id = std::nullopt,
                   const data::Scan* scan = nullptr);

  /// The policy's candidates for `descriptor` taken at `context` (temporal exclusion,
  /// window, radius gate), nearest first, at most top_k. With `policy`, that policy instead
  /// of the recognizer's.
  std::vector<Candidate> query(const std::vector<float>& descriptor,
                               const QueryContext& context) const;
  std::vector<Candidate> query(const std::vector<float>& descriptor, const QueryContext& context,
                               const LoopPolicy& policy) const;

  /// Describes the scan, queries the map, accepts the best candidate when its distance is
  /// below policy.threshold (and it passes verification when the policy verifies), then
  /// adds the scan to the map. Throws for a policy without a threshold.
  LoopDecision process(const data::Scan& scan,
                       const std::optional<Eigen::Isometry3d>& T_world_sensor, double timestamp_s,
                       std::optional<std::int64_t> frame_id = std::nullopt);

  /// Writes the map to `dir` (a descriptor bank plus the map's extras, place_map.h);
  /// `extra(folder)` may add files of the caller's before the folder is swapped in.
  void save(const std::filesystem::path& dir,
            const std::function<void(const std::filesystem::path&)>& extra = {}) const;
  /// Replaces the map with the one in `dir` (saved by save(), or a bank of `lidarpr
  /// export` made with the same model and settings). Later ids continue after its last.
  void load(const std::filesystem::path& dir);

 private:
  /// add() once the descriptor is known and checked; caller holds the write lock.
  std::int64_t add_locked(const std::vector<float>& descriptor,
                          const std::optional<Eigen::Isometry3d>& T_world_sensor,
                          double timestamp_s, std::optional<std::int64_t> frame_id,
                          const data::Scan* scan);
  std::vector<Candidate> query_locked(const std::vector<float>& descriptor,
                                      const QueryContext& context, const LoopPolicy& policy,
                                      double* search_ms) const;
  void check_entry(const std::optional<Eigen::Isometry3d>& T_world_sensor,
                   double timestamp_s) const;

  std::unique_ptr<ScanDescriber> describer_;
  LoopPolicy policy_;
  MapIndexConfig index_config_;
  PlaceMap map_;
  mutable std::shared_mutex map_mutex_;
  std::mutex describe_mutex_;
};

/// Throws lidarpr::Error naming the key when `policy` is not usable.
void check_policy(const LoopPolicy& policy);

}  // namespace lidarpr::recognition
