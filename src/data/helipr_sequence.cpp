// HeLiPR: <root>/<Seq>/LiDAR/<Sensor>/<t_ns>.bin and <root>/<Seq>/LiDAR_GT/<Sensor>_gt.txt
// (t_ns x y z qx qy qz qw in that LiDAR's frame). Poses at scan stamps are interpolated
// (exact when the stamps coincide); scans outside the ground-truth span are dropped.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "data/open_sequence.h"
#include "data/poses.h"
#include "data/scan_listing.h"
#include "data/scan_readers.h"
#include "data/sequence_formats.h"
#include "data/stamped_frames.h"

namespace lidarpr::data::detail {
namespace {

class HeliprSequence final : public Sequence {
 public:
  HeliprSequence(const DatasetConfig& config, const std::string& name, bool has_poses,
                 std::vector<FrameInfo> frames, const OpenReport& report, std::string missing,
                 std::string provenance)
      : Sequence("helipr/" + name, dataset_sensor_model(config), has_poses),
        ouster_(config.helipr.sensor == "Ouster"),
        provenance_(std::move(provenance)) {
    report_ = report;
    missing_poses_reason_ = std::move(missing);
    set_frames(std::move(frames), config.selection);
  }

  std::string provenance() const override { return provenance_; }

 protected:
  Scan read_scan(const FrameInfo& frame, ScanReadStats* stats) const override {
    return ouster_ ? read_helipr_ouster_scan(frame.scan_path, stats)
                   : read_helipr_velodyne_scan(frame.scan_path, stats);
  }

 private:
  bool ouster_;
  std::string provenance_;
};

}  // namespace

std::unique_ptr<Sequence> open_helipr_sequence(const DatasetConfig& config,
                                               const std::string& name) {
  const std::string& sensor = config.helipr.sensor;
  if (sensor != "Velodyne" && sensor != "Ouster") {
    fail(
        "dataset.helipr.sensor: '{}' is not supported (Velodyne or Ouster; the Aeva and Avia "
        "record layouts are not documented)",
        sensor);
  }
  const std::filesystem::path root(config.root);
  require_directory(root, "HeLiPR dataset.root");
  const auto files = list_scan_files(root / name / "LiDAR" / sensor, ".bin", "HeLiPR scan folder");
  const auto gt_path = root / name / "LiDAR_GT" / (sensor + "_gt.txt");
  std::error_code error;
  const bool has_poses = std::filesystem::is_regular_file(gt_path, error);

  OpenReport report;
  report.scans_on_disk = files.size();
  std::optional<PoseTrack> track;
  if (has_poses) {
    track.emplace(read_helipr_ground_truth(gt_path));
    if (track->empty()) fail("HeLiPR ground truth {} holds no pose", gt_path.string());
  }
  std::vector<FrameInfo> frames = stamped_frames(
      {"helipr", name, "HeLiPR", files, 1e-9, "the scan time in nanoseconds", "t_ns", gt_path},
      track, [](const Eigen::Isometry3d& T_world_sensor) { return T_world_sensor; }, report);
  std::string missing;
  if (!has_poses) missing = fmt::format("{} not found", gt_path.string());
  const std::string provenance =
      fmt::format("format=helipr root={} sequence={} sensor={} {}",
                  std::filesystem::absolute(root).lexically_normal().string(), name, sensor,
                  describe_selection(config.selection));
  return std::make_unique<HeliprSequence>(config, name, has_poses, std::move(frames), report,
                                          std::move(missing), provenance);
}

}  // namespace lidarpr::data::detail
