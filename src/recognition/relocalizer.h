#pragma once
/// \file
/// Relocalisation in a prior map: a new session (another day, a robot restarted or
/// kidnapped) whose pose estimates are in its own frame, against a map saved in an earlier
/// session, in the map's frame. The two share no coordinate frame, so until the session is
/// located every scan is matched against the whole map (no radius gate, verification from
/// the describer's yaw at zero translation); a verified match to a prior-map entry gives
/// the session's frame in the map's,
///   T_map_session = T_map_candidate * T_candidate_query * T_session_query^-1,
/// and from then on the scans are handed to the recognizer in the map's frame (the radius
/// gate on, as for any revisit), the session's earlier entries moved there too.
///
///   recognizer.load("map_of_A/");
///   recognition::Relocalizer relocalizer(recognizer, {});
///   for (each scan) {
///     const auto decision = relocalizer.process(scan, T_session_sensor, stamp_s);
///     for (const auto& verified : recognizer.take_verified()) relocalizer.observe(verified);
///     if (relocalizer.located()) use(relocalizer.to_map(T_session_sensor));
///   }
///
/// After location each verified match to the prior map re-anchors the session's frame (its
/// odometry drifts from the map); a SLAM back end that corrects it better (a pose graph
/// anchored to the map) hands its own estimate with set_T_map_session().
///
/// A false relocalisation moves the whole session: with `confirmations` > 1 a frame is only
/// adopted when that many verified matches agree on it.
///
/// Thread safety: observe() may run on the recognizer's worker (on_verified) while
/// process() runs on the sensor's thread; every method locks.

#include <Eigen/Geometry>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

#include "data/scan.h"
#include "recognition/place_recognizer.h"

namespace lidarpr::recognition {

/// Throws lidarpr::Error naming the key when `config` is not usable.
void check_relocalization(const RelocalizationConfig& config);

class Relocalizer {
 public:
  /// `recognizer` holds the prior map: its entries now are the map's, every later one the
  /// session's. It must outlive the relocalizer. Throws for a bad config.
  Relocalizer(PlaceRecognizer& recognizer, RelocalizationConfig config = {});

  /// The recognizer's process() with the session's own pose estimate: before location
  /// without a pose (the whole map searched), after it in the map's frame. A decision that
  /// is final (not pending) is observed at once; a pending one's verdict must reach
  /// observe() when delivered.
  LoopDecision process(const data::Scan& scan, const Eigen::Isometry3d& T_session_sensor,
                       double timestamp_s, std::optional<std::int64_t> frame_id = std::nullopt);

  /// A final decision of one of this session's scans. Returns true when it located the
  /// session (or a later match re-anchored it).
  bool observe(const LoopDecision& decision);

  bool located() const;
  /// The session's frame in the map's, once located.
  std::optional<Eigen::Isometry3d> T_map_session() const;
  /// A session pose in the map's frame (none before location).
  std::optional<Eigen::Isometry3d> to_map(const Eigen::Isometry3d& T_session) const;
  /// The back end's estimate of the session's frame (e.g. from a pose graph anchored to the
  /// map); before location it locates the session.
  void set_T_map_session(const Eigen::Isometry3d& T_map_session);
  /// The id of the scan whose match located the session.
  std::optional<std::int64_t> located_by() const;
  /// Entries of the prior map (ids below it); the session's start there.
  std::int64_t prior_entries() const { return prior_entries_; }

 private:
  /// A frame one or more verified matches gave.
  struct Hypothesis {
    Eigen::Isometry3d T_map_session;
    int matches = 0;
  };
  /// Adopts `T` as the session's frame; moves the entries added before it there. Lock held.
  void adopt(const Eigen::Isometry3d& T, std::int64_t by);
  bool agree(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const;

  PlaceRecognizer& recognizer_;
  RelocalizationConfig config_;
  std::int64_t prior_entries_ = 0;
  mutable std::mutex mutex_;
  /// The session's own pose of each of its entries (id - prior_entries_).
  std::vector<Eigen::Isometry3d> session_poses_;
  std::optional<Eigen::Isometry3d> T_map_session_;
  std::optional<std::int64_t> located_by_;
  std::vector<Hypothesis> hypotheses_;
};

}  // namespace lidarpr::recognition
