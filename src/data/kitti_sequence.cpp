// KITTI odometry: <root>/sequences/XX/{velodyne/NNNNNN.bin,calib.txt,times.txt},
// <root>/poses/XX.txt (ground truth of 00-10 only). Frame id = file number = line index
// in times and poses, so sparse folders work.
#include <fmt/format.h>

#include "core/error.h"
#include "data/open_sequence.h"
#include "data/poses.h"
#include "data/scan_listing.h"
#include "data/scan_readers.h"
#include "data/sequence_formats.h"

namespace lidarpr::data::detail {
namespace {

class KittiSequence final : public Sequence {
 public:
  KittiSequence(const DatasetConfig& config, const std::string& name, bool has_poses,
                std::vector<FrameInfo> frames, std::string missing_reason, std::string provenance)
      : Sequence("kitti/" + name, dataset_sensor_model(config), has_poses),
        provenance_(std::move(provenance)) {
    missing_poses_reason_ = std::move(missing_reason);
    report_.scans_on_disk = frames.size();
    set_frames(std::move(frames), config.selection);
  }

  std::string provenance() const override { return provenance_; }

 protected:
  Scan read_scan(const FrameInfo& frame, ScanReadStats* stats) const override {
    return read_kitti_scan(frame.scan_path, stats);
  }

 private:
  std::string provenance_;
};

}  // namespace

std::unique_ptr<Sequence> open_kitti_sequence(const DatasetConfig& config,
                                              const std::string& name) {
  const std::filesystem::path root(config.root);
  require_directory(root, "KITTI dataset.root");
  const auto sequence_dir = root / "sequences" / name;
  require_directory(sequence_dir, "KITTI sequence folder");
  const auto files = list_scan_files(sequence_dir / "velodyne", ".bin", "KITTI scan folder");
  const auto times_path = sequence_dir / "times.txt";
  const auto times = read_kitti_times(times_path);
  const auto poses_path = root / "poses" / (name + ".txt");
  std::error_code error;
  const bool has_poses = std::filesystem::is_regular_file(poses_path, error);

  std::vector<Eigen::Isometry3d> poses;
  Eigen::Isometry3d tr = Eigen::Isometry3d::Identity();
  if (has_poses) {
    poses = read_kitti_poses(poses_path);
    if (poses.size() != times.size()) {
      fail("KITTI sequence {}: {} has {} poses but {} has {} times; they must match line for line",
           name, poses_path.string(), poses.size(), times_path.string(), times.size());
    }
    tr = read_kitti_calib_tr(sequence_dir / "calib.txt");
  }

  std::vector<FrameInfo> frames;
  frames.reserve(files.size());
  for (const auto& file : files) {
    FrameInfo frame;
    frame.frame_id = numeric_stem(file, "the frame number");
    frame.scan_path = file;
    const auto line = static_cast<std::size_t>(frame.frame_id);
    if (line >= times.size()) {
      fail("KITTI scan {} is frame {}, but {} has only {} lines (frames 0..{})", file.string(),
           frame.frame_id, times_path.string(), times.size(), times.size() - 1);
    }
    frame.timestamp_s = times[line];
    if (has_poses) frame.T_world_sensor = kitti_velodyne_pose(poses[line], tr);
    frames.push_back(std::move(frame));
  }
  std::string missing;
  if (!has_poses) {
    missing = fmt::format("{} not found; KITTI publishes ground truth for sequences 00-10 only",
                          poses_path.string());
  }
  const std::string provenance =
      fmt::format("format=kitti root={} sequence={} {}",
                  std::filesystem::absolute(root).lexically_normal().string(), name,
                  describe_selection(config.selection));
  return std::make_unique<KittiSequence>(config, name, has_poses, std::move(frames),
                                         std::move(missing), provenance);
}

}  // namespace lidarpr::data::detail
