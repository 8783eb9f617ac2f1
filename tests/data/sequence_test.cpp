#include "data/sequence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "core/error.h"
#include "data/open_sequence.h"
#include "data/poses.h"
#include "data/sequence_summary.h"
#include "data_test_util.h"
#include "support/error_matchers.h"

namespace lidarpr::data {
namespace {

using lidarpr::testing::message_of;

using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

const char* kTr = "Tr: 0 -1 0 0.1 0 0 -1 0.2 1 0 0 -0.3\n";

Eigen::Isometry3d tr_pose() {
  Eigen::Isometry3d tr = Eigen::Isometry3d::Identity();
  tr.matrix().topRows<3>() << 0, -1, 0, 0.1, 0, 0, -1, 0.2, 1, 0, 0, -0.3;
  return tr;
}

/// A KITTI tree with times/poses for frames 0..5 and scans for `frames` (point count = 10 + id).
void write_kitti(const TempDir& dir, const std::string& seq, const std::vector<int>& frames,
                 bool with_poses = true) {
  std::string times, poses;
  for (int i = 0; i < 6; ++i) {
    times += fmt::format("{:.6f}\n", 0.1 * i);
    poses += testing::kitti_pose_line(testing::make_pose(2.0 * i, 0.5 * i, 0, 0.1 * i));
  }
  dir.write("sequences/" + seq + "/times.txt", times);
  dir.write("sequences/" + seq + "/calib.txt", std::string("P0: 1 0 0 0 0 1 0 0 0 0 1 0\n") + kTr);
  if (with_poses) dir.write("poses/" + seq + ".txt", poses);
  for (int id : frames) {
    dir.write(fmt::format("sequences/{}/velodyne/{:06d}.bin", seq, id),
              testing::kitti_bytes(testing::ring_points(static_cast<std::size_t>(10 + id))));
  }
}

DatasetConfig kitti_config(const TempDir& dir) {
  DatasetConfig config;
  config.format = DatasetFormat::kKitti;
  config.root = dir.path().string();
  return config;
}

TEST(KittiSequence, SparseFramesWithConvertedPoses) {
  TempDir dir;
  write_kitti(dir, "00", {0, 2, 5});
  const auto seq = open_sequence(kitti_config(dir), "00");
  EXPECT_EQ(seq->id(), "kitti/00");
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_TRUE(seq->has_poses());
  EXPECT_EQ(seq->frame(1).frame_id, 2);
  EXPECT_NEAR(seq->frame(2).timestamp_s, 0.5, 1e-12);
  const Eigen::Isometry3d expected =
      tr_pose().inverse() * testing::make_pose(10.0, 2.5, 0, 0.5) * tr_pose();
  EXPECT_TRUE(seq->frame(2).T_world_sensor.isApprox(expected, 1e-9));
  EXPECT_EQ(seq->load_scan(1).size(), 12u);
  EXPECT_EQ(seq->sensor().name, "hdl64e");
  EXPECT_EQ(seq->report().scans_on_disk, 3u);
  EXPECT_THAT(message_of([&] { seq->frame(3); }), HasSubstr("frame index 3 is out of range"));
}

TEST(KittiSequence, WithoutPosesIsReadableButRefusedForEvaluation) {
  TempDir dir;
  write_kitti(dir, "11", {0, 1}, /*with_poses=*/false);
  const auto seq = open_sequence(kitti_config(dir), "11");
  EXPECT_FALSE(seq->has_poses());
  EXPECT_EQ(seq->size(), 2u);
  EXPECT_EQ(seq->load_scan(0).size(), 10u);
  const std::string message = message_of([&] { seq->require_poses("evaluation"); });
  EXPECT_THAT(message, HasSubstr("kitti/11 has no ground-truth poses"));
  EXPECT_THAT(message, HasSubstr("00-10 only"));
  EXPECT_THAT(message, HasSubstr("evaluation needs poses"));
}

TEST(KittiSequence, ScanWithoutTimeOrPoseLine) {
  TempDir dir;
  write_kitti(dir, "00", {0, 9});
  const std::string message = message_of([&] { open_sequence(kitti_config(dir), "00"); });
  EXPECT_THAT(message, HasSubstr("000009.bin is frame 9"));
  EXPECT_THAT(message, HasSubstr("only 6 lines"));
}

TEST(KittiSequence, PosesAndTimesMustMatch) {
  TempDir dir;
  write_kitti(dir, "00", {0});
  dir.write("poses/00.txt", testing::kitti_pose_line(Eigen::Isometry3d::Identity()));
  const std::string message = message_of([&] { open_sequence(kitti_config(dir), "00"); });
  EXPECT_THAT(message, HasSubstr("has 1 poses but"));
  EXPECT_THAT(message, HasSubstr("has 6 times"));
}

TEST(KittiSequence, MissingFoldersAndBadNames) {
  TempDir dir;
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(dir), "03"); }),
              HasSubstr("KITTI sequence folder"));
  auto config = kitti_config(dir);
  config.root = (dir / "absent").string();
  EXPECT_THAT(message_of([&] { open_sequence(config, "00"); }), HasSubstr("does not exist"));
  config.root.clear();
  EXPECT_THAT(message_of([&] { open_sequence(config, "00"); }), HasSubstr("dataset.root is empty"));
  write_kitti(dir, "00", {0});
  dir.write("sequences/00/velodyne/scan_a.bin", testing::kitti_bytes(testing::ring_points(4)));
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(dir), "00"); }),
              HasSubstr("the name must be the frame number (digits only), got 'scan_a'"));
  TempDir empty;
  empty.write("sequences/00/times.txt", "0\n");
  std::filesystem::create_directories(empty / "sequences/00/velodyne");
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(empty), "00"); }),
              HasSubstr("holds no .bin files"));
}

TEST(KittiSequence, LinkLoopsAndDanglingLinksAreNamed) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1});
  const auto velodyne = dir / "sequences/00/velodyne";
  std::filesystem::create_symlink("000777.bin", velodyne / "000777.bin");  // points at itself
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(dir), "00"); }),
              HasSubstr("000777.bin is not a regular file (Too many levels of symbolic links)"));
  std::filesystem::remove(velodyne / "000777.bin");
  std::filesystem::create_symlink("absent.bin", velodyne / "000778.bin");
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(dir), "00"); }),
              HasSubstr("000778.bin is not a regular file"));
}

TEST(KittiSequence, DuplicateFrameIds) {
  TempDir dir;
  write_kitti(dir, "00", {1});
  dir.write("sequences/00/velodyne/1.bin", testing::kitti_bytes(testing::ring_points(4)));
  EXPECT_THAT(message_of([&] { open_sequence(kitti_config(dir), "00"); }),
              HasSubstr("repeats or precedes"));
}

TEST(FrameSelection, RangeStrideAndDistance) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1, 2, 3, 4, 5});
  auto config = kitti_config(dir);
  config.selection.every = 2;
  auto seq = open_sequence(config, "00");
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_EQ(seq->frame(1).frame_id, 2);
  EXPECT_EQ(seq->report().dropped_by_selection, 3u);

  config.selection = {};
  config.selection.first = 2;
  config.selection.last = 4;
  seq = open_sequence(config, "00");
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_EQ(seq->frame(0).frame_id, 2);
  EXPECT_EQ(seq->frame(2).frame_id, 4);

  // Consecutive frames are ~2.06 m apart (x += 2, y += 0.5 in cam0 = z, x in velodyne).
  config.selection = {};
  config.selection.min_distance_m = 3.0;
  seq = open_sequence(config, "00");
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_EQ(seq->frame(1).frame_id, 2);
  EXPECT_EQ(seq->frame(2).frame_id, 4);

  TempDir bare;
  write_kitti(bare, "12", {0}, false);
  auto no_poses = kitti_config(bare);
  no_poses.selection.min_distance_m = 1.0;
  EXPECT_THAT(message_of([&] { open_sequence(no_poses, "12"); }), HasSubstr("needs poses"));
}

TEST(Sequence, EmptyScanAndBadRingAreReportedByLoad) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1});
  dir.write("sequences/00/velodyne/000001.bin", "");
  const auto seq = open_sequence(kitti_config(dir), "00");
  const std::string message = message_of([&] { seq->load_scan(1); });
  EXPECT_THAT(message, HasSubstr("reading frame 1 (index 1) of kitti/00"));
  EXPECT_THAT(message, HasSubstr("is empty"));
}

TEST(Sequence, ConcurrentLoadsMatchSequentialOnes) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1, 2, 3, 4, 5});
  const auto seq = open_sequence(kitti_config(dir), "00");
  std::vector<std::size_t> expected;
  for (std::size_t i = 0; i < seq->size(); ++i) expected.push_back(seq->load_scan(i).size());
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 50; ++round) {
        const std::size_t i = static_cast<std::size_t>((round + t) % 6);
        if (seq->load_scan(i).size() != expected[i]) ++mismatches;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Sequence, CheckReportsEveryBadFile) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1, 2, 3});
  dir.write("sequences/00/velodyne/000001.bin", std::string(17, '\0'));
  dir.write("sequences/00/velodyne/000003.bin", "");
  auto points = testing::ring_points(8);
  points[0].x = std::nanf("");
  dir.write("sequences/00/velodyne/000002.bin", testing::kitti_bytes(points));
  const auto seq = open_sequence(kitti_config(dir), "00");
  int calls = 0;
  const CheckResult result = check_sequence(*seq, [&] { ++calls; });
  EXPECT_EQ(result.checked, 4u);
  EXPECT_EQ(calls, 4);
  ASSERT_EQ(result.problems.size(), 2u);
  EXPECT_EQ(result.problems[0].frame_id, 1);
  EXPECT_THAT(result.problems[0].message, HasSubstr("17 bytes"));
  EXPECT_EQ(result.problems[1].frame_id, 3);
  EXPECT_EQ(result.files_with_non_finite, 1u);
  EXPECT_EQ(result.dropped_non_finite, 1u);
}

TEST(Sequence, SummaryCountsRevisits) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1, 2, 3, 4, 5});
  const auto seq = open_sequence(kitti_config(dir), "00");
  RevisitCriteria criteria;
  criteria.distance_m = 2.5;  // neighbours are 2.06 m apart
  auto summary = summarise_sequence(*seq, criteria, 3);
  EXPECT_EQ(summary.frames, 6u);
  EXPECT_EQ(summary.queries_with_revisit, 6u);
  double length = 0;
  for (int i = 1; i < 6; ++i) {
    const auto at = [](int k) -> Eigen::Vector3d {
      return (tr_pose().inverse() * testing::make_pose(2.0 * k, 0.5 * k, 0, 0.1 * k) * tr_pose())
          .translation();
    };
    length += (at(i) - at(i - 1)).norm();
  }
  EXPECT_NEAR(summary.trajectory_length_m, length, 1e-9);
  EXPECT_GT(length, 10.0);
  EXPECT_EQ(summary.sampled_scans, 3u);
  EXPECT_EQ(summary.min_points, 10u);
  EXPECT_EQ(summary.max_points, 15u);
  EXPECT_NEAR(summary.last_time_s - summary.first_time_s, 0.5, 1e-9);
  criteria.exclude_frames = 1;
  summary = summarise_sequence(*seq, criteria, 1);
  EXPECT_EQ(summary.queries_with_revisit, 0u);
}

TEST(DatasetIdentity, ChangesWithSelectionAndFiles) {
  TempDir dir;
  write_kitti(dir, "00", {0, 1, 2});
  auto config = kitti_config(dir);
  const std::string a = dataset_identity(*open_sequence(config, "00"));
  EXPECT_EQ(a.size(), 16u);
  EXPECT_EQ(a, dataset_identity(*open_sequence(config, "00")));
  config.selection.every = 2;
  EXPECT_NE(a, dataset_identity(*open_sequence(config, "00")));
  config.selection.every = 1;
  config.sensor.model = "hdl64e_fov";
  EXPECT_NE(a, dataset_identity(*open_sequence(config, "00")));
  config.sensor.model.clear();
  dir.write("sequences/00/velodyne/000001.bin", testing::kitti_bytes(testing::ring_points(40)));
  EXPECT_NE(a, dataset_identity(*open_sequence(config, "00")));
}

// ---------------------------------------------------------------------------------------
// NCLT

constexpr std::int64_t kT0 = 1326652795000000;

void write_nclt(const TempDir& dir, const std::string& gt) {
  for (int k = 0; k < 3; ++k) {
    std::string bytes;
    testing::append_nclt(bytes, 5.0, 1.0, 2.0, 100, 3);
    testing::append_nclt(bytes, -3.0, 4.0, -1.0, 10, 31);
    dir.write(fmt::format("2012-01-15/velodyne_sync/{}.bin", kT0 + 100000 * k), bytes);
  }
  dir.write("ground_truth/groundtruth_2012-01-15.csv", gt);
}

DatasetConfig nclt_config(const TempDir& dir, NcltAxes axes) {
  DatasetConfig config;
  config.format = DatasetFormat::kNclt;
  config.root = dir.path().string();
  config.nclt_axes = axes;
  return config;
}

TEST(NcltSequence, InterpolatesPosesAndDropsScansOutsideGroundTruth) {
  TempDir dir;
  // Ground truth covers scans 0 and 1 (and a NaN row); scan 2 lies after it.
  write_nclt(dir, fmt::format("{},nan,nan,nan,nan,nan,nan\n{},0,0,0,0,0,0\n{},10,0,0,0,0,0\n",
                              kT0 - 50000, kT0 - 50000 + 1, kT0 + 150000));
  const auto seq = open_sequence(nclt_config(dir, NcltAxes::kRaw), "2012-01-15");
  EXPECT_EQ(seq->id(), "nclt/2012-01-15");
  ASSERT_EQ(seq->size(), 2u);
  EXPECT_EQ(seq->report().scans_on_disk, 3u);
  EXPECT_EQ(seq->report().dropped_without_pose, 1u);
  EXPECT_EQ(seq->report().dropped_nan_pose_rows, 1u);
  EXPECT_EQ(seq->frame(1).frame_id, 1);
  EXPECT_NEAR(seq->frame(0).timestamp_s, 1326652795.0, 1e-6);
  // Body position at scan 1 (t0 + 0.1 s): 10 * (0.15 - ~0) / 0.2 ~= 7.5 m, plus H's offset.
  const Eigen::Isometry3d H = nclt_body_to_velodyne();
  const double f = static_cast<double>(150000 - 1) / static_cast<double>(200000 - 1);
  EXPECT_NEAR(seq->frame(1).T_world_sensor.translation().x(), 10 * f + H.translation().x(), 1e-9);
  EXPECT_EQ(seq->sensor().name, "hdl32e");
  EXPECT_EQ(seq->load_scan(0).ring[1], 31);
}

TEST(NcltSequence, AxisConventionsAgreeInTheWorld) {
  TempDir dir;
  write_nclt(dir, fmt::format("{},1,2,3,0.1,0.2,0.3\n{},2,2,3,0.1,0.2,0.4\n", kT0, kT0 + 200000));
  std::vector<Eigen::Vector3d> world;
  for (NcltAxes axes : {NcltAxes::kRaw, NcltAxes::kPaper, NcltAxes::kUpright}) {
    const auto seq = open_sequence(nclt_config(dir, axes), "2012-01-15");
    const Scan scan = seq->load_scan(1);
    const Point& p = scan.points[1];
    world.push_back(seq->frame(1).T_world_sensor * Eigen::Vector3d(p.x, p.y, p.z));
    if (axes != NcltAxes::kRaw) {
      EXPECT_EQ(seq->sensor().name, "hdl32e_upside_down");
      EXPECT_NEAR(seq->sensor().elevations_deg[0], 30.67, 1e-9);
    }
  }
  EXPECT_TRUE(world[0].isApprox(world[1], 1e-5));
  EXPECT_TRUE(world[0].isApprox(world[2], 1e-5));
}

TEST(NcltSequence, BadGroundTruthAndNoOverlap) {
  TempDir dir;
  write_nclt(dir, fmt::format("{},0,0,0,0,0,0\n{},0,0,0,0,0,0\n", kT0 + 100, kT0 + 100));
  std::string message =
      message_of([&] { open_sequence(nclt_config(dir, NcltAxes::kPaper), "2012-01-15"); });
  EXPECT_THAT(message, HasSubstr("groundtruth_2012-01-15.csv:2"));
  EXPECT_THAT(message, HasSubstr("duplicate"));
  dir.write("ground_truth/groundtruth_2012-01-15.csv", "1,0,0,0,0,0,0\n2,0,0,0,0,0,0\n");
  message = message_of([&] { open_sequence(nclt_config(dir, NcltAxes::kPaper), "2012-01-15"); });
  EXPECT_THAT(message, HasSubstr("none of the 3 scans lies within the ground-truth span"));
  dir.write("2012-01-15/velodyne_sync/123abc.bin", "12345678");
  message = message_of([&] { open_sequence(nclt_config(dir, NcltAxes::kPaper), "2012-01-15"); });
  EXPECT_THAT(message, HasSubstr("123abc"));
}

TEST(NcltSequence, RingBeyondSensorModelIsAnError) {
  TempDir dir;
  write_nclt(dir, fmt::format("{},0,0,0,0,0,0\n{},1,0,0,0,0,0\n", kT0, kT0 + 300000));
  auto config = nclt_config(dir, NcltAxes::kPaper);
  config.sensor.model = "vlp16";
  const auto seq = open_sequence(config, "2012-01-15");
  const std::string message = message_of([&] { seq->load_scan(0); });
  EXPECT_THAT(message, HasSubstr("ring id 31"));
  EXPECT_THAT(message, HasSubstr("'vlp16' has 16 beams"));
}

// ---------------------------------------------------------------------------------------
// HeLiPR

TEST(HeliprSequence, VelodyneWithGroundTruth) {
  TempDir dir;
  const std::int64_t t0 = 1692000000000000000;
  for (int k = 0; k < 3; ++k) {
    std::string bytes;
    testing::append_helipr_velodyne(bytes, {1, 2, 3, 4}, static_cast<std::uint16_t>(k), 0.01f);
    dir.write(fmt::format("Roundabout01/LiDAR/Velodyne/{}.bin", t0 + 100000000 * k), bytes);
  }
  dir.write("Roundabout01/LiDAR_GT/Velodyne_gt.txt",
            fmt::format("{} 0 0 0 0 0 0 1\n{} 1 0 0 0 0 0 1\n{} 2 0 0 0 0 0 1\n", t0,
                        t0 + 100000000, t0 + 200000000));
  DatasetConfig config;
  config.format = DatasetFormat::kHelipr;
  config.root = dir.path().string();
  const auto seq = open_sequence(config, "Roundabout01");
  EXPECT_EQ(seq->id(), "helipr/Roundabout01");
  ASSERT_EQ(seq->size(), 3u);
  EXPECT_EQ(seq->sensor().name, "vlp16");
  EXPECT_NEAR(seq->frame(2).T_world_sensor.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(seq->frame(1).timestamp_s - seq->frame(0).timestamp_s, 0.1, 1e-6);
  EXPECT_EQ(seq->load_scan(2).ring[0], 2);

  config.helipr.sensor = "Ouster";
  EXPECT_THAT(message_of([&] { open_sequence(config, "Roundabout01"); }),
              HasSubstr("HeLiPR scan folder"));
  std::filesystem::create_directories(dir / "Roundabout01/LiDAR/Ouster");
  dir.write("Roundabout01/LiDAR/Ouster/1.bin", std::string(26, '\0'));
  EXPECT_THAT(message_of([&] { open_sequence(config, "Roundabout01"); }),
              HasSubstr("has no default sensor"));
}

// ---------------------------------------------------------------------------------------
// Generic

TEST(GenericSequence, PcdWithTumPoses) {
  TempDir dir;
  std::string tum;
  for (int k = 0; k < 3; ++k) {
    dir.write(fmt::format("warehouse/scans/{}.pcd", k * 5),
              testing::ascii_pcd("x y z intensity", {{1, 2, 3, 0.5f}, {2, 3, 4, 0.5f}}));
    tum += testing::tum_line(100.0 + k, testing::make_pose(k, 2 * k, 0, 0.2 * k));
  }
  dir.write("warehouse/poses.txt", tum);
  DatasetConfig config;
  config.format = DatasetFormat::kGeneric;
  config.root = dir.path().string();
  config.sensor.model = "xt32m2x";
  const auto seq = open_sequence(config, "warehouse");
  ASSERT_EQ(seq->size(), 3u);
  // Natural order: 0, 5, 10 (not "0", "10", "5").
  EXPECT_EQ(seq->frame(2).scan_path.filename(), "10.pcd");
  EXPECT_NEAR(seq->frame(2).T_world_sensor.translation().y(), 4.0, 1e-9);
  EXPECT_EQ(seq->frame(1).timestamp_s, 101.0);
  EXPECT_EQ(seq->load_scan(0).size(), 2u);

  dir.write("warehouse/poses.txt", tum.substr(0, tum.rfind('\n', tum.size() - 2) + 1));
  EXPECT_THAT(message_of([&] { open_sequence(config, "warehouse"); }),
              HasSubstr("3 scan files in"));
  config.generic.pose_format = PoseFormat::kNone;
  const auto bare = open_sequence(config, "warehouse");
  EXPECT_FALSE(bare->has_poses());
  EXPECT_NEAR(bare->frame(2).timestamp_s, 0.2, 1e-12);
  config.sensor.model.clear();
  EXPECT_THAT(message_of([&] { open_sequence(config, "warehouse"); }),
              HasSubstr("has no default sensor"));
}

TEST(GenericSequence, BinWithKittiPoses) {
  TempDir dir;
  std::string poses;
  for (int k = 0; k < 2; ++k) {
    dir.write(fmt::format("run1/velodyne/{:06d}.bin", k),
              testing::kitti_bytes(testing::ring_points(5)));
    poses += testing::kitti_pose_line(testing::make_pose(3.0 * k, 0, 0, 0));
  }
  dir.write("run1/poses.kitti", poses);
  DatasetConfig config;
  config.format = DatasetFormat::kGeneric;
  config.root = dir.path().string();
  config.sensor.rings = 32;
  config.sensor.fov_up_deg = 15;
  config.sensor.fov_down_deg = -16;
  config.generic.scan_format = ScanFormat::kBin;
  config.generic.scans = "velodyne";
  config.generic.pose_format = PoseFormat::kKitti;
  config.generic.poses = "poses.kitti";
  config.generic.frame_period_s = 0.05;
  const auto seq = open_sequence(config, "run1");
  ASSERT_EQ(seq->size(), 2u);
  EXPECT_EQ(seq->sensor().rings(), 32);
  EXPECT_NEAR(seq->frame(1).timestamp_s, 0.05, 1e-12);
  EXPECT_NEAR(seq->frame(1).T_world_sensor.translation().x(), 3.0, 1e-9);
  EXPECT_THAT(message_of([&] { open_sequence(config, "run2"); }),
              HasSubstr("generic sequence folder"));
}

}  // namespace
}  // namespace lidarpr::data
