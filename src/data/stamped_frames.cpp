#include "data/stamped_frames.h"

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "data/scan_listing.h"

namespace lidarpr::data {

std::vector<FrameInfo> stamped_frames(const StampedScans& scans,
                                      const std::optional<PoseTrack>& track,
                                      const SensorPose& sensor_pose, OpenReport& report) {
  std::vector<FrameInfo> frames;
  frames.reserve(scans.files.size());
  for (std::size_t i = 0; i < scans.files.size(); ++i) {
    const std::int64_t stamp = numeric_stem(scans.files[i], scans.stamp_meaning);
    FrameInfo frame;
    frame.frame_id = static_cast<std::int64_t>(i);
    frame.timestamp_s = static_cast<double>(stamp) * scans.seconds_per_stamp;
    frame.scan_path = scans.files[i];
    if (track) {
      const auto pose = track->at(stamp);
      if (!pose) {
        ++report.dropped_without_pose;
        continue;
      }
      frame.T_world_sensor = sensor_pose(*pose);
    }
    frames.push_back(std::move(frame));
  }
  if (track && frames.empty()) {
    fail(
        "{} sequence {}: none of the {} scans lies within the ground-truth span of {} "
        "({} {} .. {})",
        scans.dataset_title, scans.sequence, scans.files.size(), scans.ground_truth.string(),
        scans.stamp_name, track->first_stamp(), track->last_stamp());
  }
  if (report.dropped_without_pose > 0) {
    spdlog::warn("{}/{}: {} of {} scans lie outside the ground-truth time span and were dropped",
                 scans.dataset, scans.sequence, report.dropped_without_pose, scans.files.size());
  }
  return frames;
}

}  // namespace lidarpr::data
