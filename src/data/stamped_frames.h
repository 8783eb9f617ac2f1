#pragma once
/// \file
/// The frames of a sequence whose scan files are named by their integer time stamp (NCLT:
/// microseconds, HeLiPR: nanoseconds) and whose poses come from a ground-truth track
/// interpolated at those stamps: what the NCLT and HeLiPR readers share.

#include <Eigen/Geometry>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "data/poses.h"
#include "data/sequence.h"

namespace lidarpr::data {

/// The sensor's pose from the track's pose at the scan's stamp (NCLT: body to Velodyne).
using SensorPose = std::function<Eigen::Isometry3d(const Eigen::Isometry3d& T_world_track)>;

struct StampedScans {
  std::string dataset;                       ///< "nclt", "helipr": the warning's prefix
  std::string sequence;                      ///< The sequence name
  std::string dataset_title;                 ///< "NCLT", "HeLiPR": the error's prefix
  std::vector<std::filesystem::path> files;  ///< In time order (list_scan_files)
  double seconds_per_stamp = 1e-6;           ///< 1e-6 for us, 1e-9 for ns
  const char* stamp_meaning = "";            ///< "the scan time in microseconds"
  const char* stamp_name = "";               ///< "utime", "t_ns": the span in the error
  std::filesystem::path ground_truth;        ///< The track's file, for messages
};

/// One frame per file (frame ids 0, 1, ... in file order, the stamp in seconds). With
/// `track`, each frame is posed T_world_sensor = sensor_pose(track(stamp)); a scan
/// outside the track's span is dropped, counted in report.dropped_without_pose and
/// warned about. Throws lidarpr::Error naming the sequence and the span when every scan
/// was dropped, and naming the file for a stem that is not a stamp.
std::vector<FrameInfo> stamped_frames(const StampedScans& scans,
                                      const std::optional<PoseTrack>& track,
                                      const SensorPose& sensor_pose, OpenReport& report);

}  // namespace lidarpr::data
