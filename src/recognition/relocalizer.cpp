#include "recognition/relocalizer.h"

#include <cmath>

#include "core/error.h"

namespace lidarpr::recognition {

void check_relocalization(const RelocalizationConfig& c) {
  if (c.confirmations < 1) {
    fail("loop.relocalization.confirmations: got {}, expected >= 1", c.confirmations);
  }
  if (!(c.agreement_m > 0) || !std::isfinite(c.agreement_m)) {
    fail("loop.relocalization.agreement_m: got {}, expected a finite value > 0", c.agreement_m);
  }
  if (!(c.agreement_deg > 0) || !(c.agreement_deg <= 180)) {
    fail("loop.relocalization.agreement_deg: got {}, expected a value in (0, 180]",
         c.agreement_deg);
  }
}

Relocalizer::Relocalizer(PlaceRecognizer& recognizer, RelocalizationConfig config)
    : recognizer_(recognizer),
      config_(config),
      prior_entries_(static_cast<std::int64_t>(recognizer.size())) {
  check_relocalization(config_);
}

LoopDecision Relocalizer::process(const data::Scan& scan, const Eigen::Isometry3d& T_session_sensor,
                                  double timestamp_s, std::optional<std::int64_t> frame_id) {
  if (!T_session_sensor.matrix().allFinite()) {
    fail("the session's pose estimate holds a non-finite value (NaN or infinity)");
  }
  std::optional<Eigen::Isometry3d> handed;
  {
    std::lock_guard lock(mutex_);
    if (T_map_session_) handed = *T_map_session_ * T_session_sensor;
  }
  LoopDecision decision = recognizer_.process(scan, handed, timestamp_s, frame_id);
  {
    std::lock_guard lock(mutex_);
    const auto expected = prior_entries_ + static_cast<std::int64_t>(session_poses_.size());
    if (decision.id != expected) {
      fail(
          "the relocalizer's session expected entry {} for this scan, the recognizer gave {}: "
          "entries were added to it besides the session's scans",
          expected, decision.id);
    }
    session_poses_.push_back(T_session_sensor);
    // Located while this scan was processed: its entry joins the map's frame too.
    if (!handed && T_map_session_) {
      recognizer_.set_poses(decision.id, {*T_map_session_ * T_session_sensor});
    }
  }
  if (!decision.pending) observe(decision);
  return decision;
}

bool Relocalizer::agree(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const {
  const Eigen::Isometry3d d = a.inverse() * b;
  const double angle_deg = Eigen::AngleAxisd(d.rotation()).angle() * 180.0 / M_PI;
  return d.translation().norm() <= config_.agreement_m && angle_deg <= config_.agreement_deg;
}

bool Relocalizer::observe(const LoopDecision& decision) {
  if (decision.pending || !decision.accepted || !decision.verification || !decision.candidate ||
      decision.candidate->id >= prior_entries_) {
    return false;
  }
  const auto T_map_candidate = recognizer_.entry(decision.candidate->id).T_world_sensor;
  if (!T_map_candidate) return false;  // a map entry without a pose places nothing
  std::lock_guard lock(mutex_);
  const std::int64_t index = decision.id - prior_entries_;
  if (index < 0 || index >= static_cast<std::int64_t>(session_poses_.size())) {
    fail("observe: decision {} is not one of this session's scans (entries {} to {})", decision.id,
         prior_entries_, prior_entries_ + static_cast<std::int64_t>(session_poses_.size()) - 1);
  }
  const Eigen::Isometry3d T = *T_map_candidate * decision.verification->T_candidate_query *
                              session_poses_[static_cast<std::size_t>(index)].inverse();
  if (T_map_session_) {  // re-anchored: the session's odometry drifts from the map
    T_map_session_ = T;
    return true;
  }
  Hypothesis* same = nullptr;
  for (Hypothesis& h : hypotheses_) {
    if (agree(h.T_map_session, T)) same = &h;
  }
  if (same == nullptr) {
    hypotheses_.push_back({T, 0});
    same = &hypotheses_.back();
  }
  same->T_map_session = T;  // the latest: the least drift since
  if (++same->matches < config_.confirmations) return false;
  adopt(T, decision.id);
  return true;
}

void Relocalizer::adopt(const Eigen::Isometry3d& T, std::int64_t by) {
  T_map_session_ = T;
  if (by >= 0) located_by_ = by;
  hypotheses_.clear();
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(session_poses_.size());
  for (const auto& p : session_poses_) poses.push_back(T * p);
  if (!poses.empty()) recognizer_.set_poses(prior_entries_, poses);
}

void Relocalizer::set_T_map_session(const Eigen::Isometry3d& T_map_session) {
  if (!T_map_session.matrix().allFinite()) {
    fail("set_T_map_session: the transform holds a non-finite value");
  }
  std::lock_guard lock(mutex_);
  if (T_map_session_) {
    T_map_session_ = T_map_session;
  } else {
    adopt(T_map_session, -1);
  }
}

bool Relocalizer::located() const {
  std::lock_guard lock(mutex_);
  return T_map_session_.has_value();
}

std::optional<Eigen::Isometry3d> Relocalizer::T_map_session() const {
  std::lock_guard lock(mutex_);
  return T_map_session_;
}

std::optional<Eigen::Isometry3d> Relocalizer::to_map(const Eigen::Isometry3d& T_session) const {
  std::lock_guard lock(mutex_);
  if (!T_map_session_) return std::nullopt;
  return *T_map_session_ * T_session;
}

std::optional<std::int64_t> Relocalizer::located_by() const {
  std::lock_guard lock(mutex_);
  return located_by_;
}

}  // namespace lidarpr::recognition
