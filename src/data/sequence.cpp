#include "data/sequence.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/error.h"

namespace lidarpr::data {

Sequence::Sequence(std::string id, SensorModel sensor, bool has_poses)
    : id_(std::move(id)), sensor_(std::move(sensor)), has_poses_(has_poses) {}

const FrameInfo& Sequence::frame(std::size_t i) const {
  if (i >= frames_.size()) {
    fail("frame index {} is out of range: sequence {} has {} frames", i, id_, frames_.size());
  }
  return frames_[i];
}

Scan Sequence::load_scan(std::size_t i, ScanReadStats* stats) const {
  const FrameInfo& info = frame(i);
  return with_context(fmt::format("reading frame {} (index {}) of {}", info.frame_id, i, id_), [&] {
    ScanReadStats local;
    ScanReadStats& seen = stats != nullptr ? *stats : local;
    Scan scan = read_scan(info, &seen);
    if (seen.dropped_non_finite > 0) {
      spdlog::debug("{}: dropped {} NaN/Inf points of {} in {}", id_, seen.dropped_non_finite,
                    seen.records, info.scan_path.string());
    }
    if (scan.empty()) fail("scan file {} holds no points", info.scan_path.string());
    if (scan.has_ring()) {
      const auto top = *std::max_element(scan.ring.begin(), scan.ring.end());
      if (top >= sensor_.rings()) {
        fail(
            "scan file {} has ring id {}, but the sensor model '{}' has {} beams (set "
            "dataset.sensor to the sensor that recorded it)",
            info.scan_path.string(), top, sensor_.name, sensor_.rings());
      }
    }
    return scan;
  });
}

void Sequence::require_poses(std::string_view purpose) const {
  if (has_poses_) return;
  fail(
      "sequence {} has no ground-truth poses ({}); it can be described and exported, but {} "
      "needs poses",
      id_, missing_poses_reason_.empty() ? "none given" : missing_poses_reason_, purpose);
}

void Sequence::set_frames(std::vector<FrameInfo> all, const FrameSelectionConfig& selection) {
  for (std::size_t i = 1; i < all.size(); ++i) {
    const FrameInfo& a = all[i - 1];
    const FrameInfo& b = all[i];
    if (b.frame_id <= a.frame_id) {
      fail("sequence {}: frame id {} ({}) repeats or precedes {} ({})", id_, b.frame_id,
           b.scan_path.string(), a.frame_id, a.scan_path.string());
    }
    if (!(b.timestamp_s > a.timestamp_s)) {
      fail(
          "sequence {}: timestamps are not strictly increasing: frame {} ({}) at {:.6f} s "
          "follows frame {} ({}) at {:.6f} s",
          id_, b.frame_id, b.scan_path.string(), b.timestamp_s, a.frame_id, a.scan_path.string(),
          a.timestamp_s);
    }
  }
  frames_ = with_context(fmt::format("selecting frames of {}", id_),
                         [&] { return select_frames(all, selection, has_poses_); });
  report_.dropped_by_selection = all.size() - frames_.size();
}

std::vector<FrameInfo> select_frames(const std::vector<FrameInfo>& frames,
                                     const FrameSelectionConfig& selection, bool has_poses) {
  if (selection.every < 1) fail("dataset.selection.every must be >= 1, got {}", selection.every);
  if (selection.min_distance_m > 0 && !has_poses) {
    fail("dataset.selection.min_distance_m = {} needs poses, and this sequence has none",
         selection.min_distance_m);
  }
  std::vector<FrameInfo> kept;
  std::size_t in_range = 0;
  const FrameInfo* last_kept = nullptr;
  for (const auto& frame : frames) {
    if (frame.frame_id < selection.first) continue;
    if (selection.last && frame.frame_id > *selection.last) continue;
    if (in_range++ % static_cast<std::size_t>(selection.every) != 0) continue;
    if (selection.min_distance_m > 0 && last_kept != nullptr &&
        (frame.T_world_sensor.translation() - last_kept->T_world_sensor.translation()).norm() <
            selection.min_distance_m) {
      continue;
    }
    kept.push_back(frame);
    last_kept = &frame;
  }
  return kept;
}

FrameSet frame_set_of(const Sequence& sequence) {
  FrameSet set;
  set.positions.reserve(sequence.size());
  set.times.reserve(sequence.size());
  set.frame_ids.reserve(sequence.size());
  set.headings.reserve(sequence.size());
  for (const auto& frame : sequence.frames()) {
    set.positions.push_back(frame.T_world_sensor.translation());
    set.times.push_back(frame.timestamp_s);
    set.frame_ids.push_back(frame.frame_id);
    set.headings.push_back(frame.T_world_sensor.linear().col(0).normalized());
  }
  return set;
}

double trajectory_length(const Sequence& sequence) {
  double length = 0;
  for (std::size_t i = 1; i < sequence.size(); ++i) {
    length += (sequence.frame(i).T_world_sensor.translation() -
               sequence.frame(i - 1).T_world_sensor.translation())
                  .norm();
  }
  return length;
}

}  // namespace lidarpr::data
