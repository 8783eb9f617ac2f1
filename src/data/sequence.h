#pragma once
/// \file
/// A sequence of LiDAR frames with lazy scan access: opening a sequence reads only the
/// file list, times and poses; scans are read when asked for, so a 30k-frame sequence
/// never sits in memory.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "data/dataset_config.h"
#include "data/ground_truth.h"
#include "data/scan.h"
#include "data/scan_readers.h"
#include "data/sensor_model.h"

namespace lidarpr::data {

struct FrameInfo {
  /// KITTI: the file number (= line in poses and times). Other formats: the index of the
  /// scan in the time-sorted folder listing, before selection, so frame-id differences
  /// count scans (RevisitCriteria::exclude_frames).
  std::int64_t frame_id = 0;
  /// [s]: KITTI from times.txt; NCLT/HeLiPR UNIX time from the file name; generic from the
  /// TUM pose file or frame_id * frame_period_s.
  double timestamp_s = 0;
  /// Sensor pose in the sequence's world frame; identity when the sequence has no poses.
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  std::filesystem::path scan_path;
};

/// Frames found and dropped while opening, for `dataset info` and logs.
struct OpenReport {
  std::size_t scans_on_disk = 0;          ///< Scan files in the folder
  std::size_t dropped_without_pose = 0;   ///< Scans outside the ground-truth time span
  std::size_t dropped_by_selection = 0;   ///< Removed by range, stride or distance
  std::size_t dropped_nan_pose_rows = 0;  ///< Ground-truth rows with NaN (NCLT)
};

class Sequence {
 public:
  virtual ~Sequence() = default;
  Sequence(const Sequence&) = delete;
  Sequence& operator=(const Sequence&) = delete;

  /// "<format>/<name>", e.g. "kitti/00", "nclt/2012-01-15".
  std::string id() const { return id_; }
  /// Frames after selection.
  std::size_t size() const { return frames_.size(); }
  bool empty() const { return frames_.empty(); }
  /// Frame `i` (0 <= i < size()); throws lidarpr::Error for an index out of range.
  const FrameInfo& frame(std::size_t i) const;
  const std::vector<FrameInfo>& frames() const { return frames_; }
  /// Reads the scan of frame `i`. Safe to call concurrently from several threads. Throws
  /// lidarpr::Error naming the frame and file for a bad file, an empty scan, or a ring id
  /// beyond the sensor model. `stats`, when given, receives the record and NaN/Inf counts.
  Scan load_scan(std::size_t i, ScanReadStats* stats = nullptr) const;
  const SensorModel& sensor() const { return sensor_; }
  /// False for sequences without ground truth (KITTI 11-21, generic pose_format none).
  bool has_poses() const { return has_poses_; }
  /// Throws lidarpr::Error explaining that `purpose` (e.g. "evaluation") needs poses when
  /// the sequence has none.
  void require_poses(std::string_view purpose) const;
  const OpenReport& report() const { return report_; }
  /// Format, root, sequence and conventions, as text: part of dataset_identity.
  virtual std::string provenance() const = 0;

 protected:
  Sequence(std::string id, SensorModel sensor, bool has_poses);
  /// Decodes one scan file (no bounds or emptiness checks: load_scan does them).
  virtual Scan read_scan(const FrameInfo& frame, ScanReadStats* stats) const = 0;
  /// Installs the frames found on disk (sorted by frame id and time): checks that ids and
  /// times strictly increase, then applies `selection`.
  void set_frames(std::vector<FrameInfo> all, const FrameSelectionConfig& selection);
  OpenReport report_;
  std::string missing_poses_reason_;  ///< Why has_poses() is false, for require_poses

 private:
  std::string id_;
  SensorModel sensor_;
  bool has_poses_;
  std::vector<FrameInfo> frames_;
};

/// Applies range (frame ids first..last), stride (every k-th of those) and travelled
/// distance (a frame at least min_distance_m from the last kept one, 3-D) in that order.
/// Throws for a distance selection without poses.
std::vector<FrameInfo> select_frames(const std::vector<FrameInfo>& frames,
                                     const FrameSelectionConfig& selection, bool has_poses);

/// Positions, times and frame ids of all frames, for find_positives.
FrameSet frame_set_of(const Sequence& sequence);

/// Total path length [m] along the frames (sum of distances between consecutive poses).
double trajectory_length(const Sequence& sequence);

}  // namespace lidarpr::data
