// The commands a user runs on a robot's recording, against the same commands on the KITTI
// folder the recording was made of (tests/rosbag/write_ros1_bag.py: the 34 real KITTI 00
// scans as an Ouster-style PointCloud2, organised and padded with NaN points, with their
// poses as tf): `dataset info` lists the topics, `export` gives the same descriptors, and
// `lidarpr loop` the same closures.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "core/npy.h"
#include "rosbag/recording_fixture.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

/// The two configs: one reads ../shared's KITTI folder, one the bag; everything else alike
/// (Scan Context, no odometry noise, so that the replays differ only by their input).
struct Configs {
  fs::path kitti;
  fs::path bag;
};

Configs write_configs(const TempDir& work, const fs::path& shared, const fs::path& bag) {
  const std::string common = fmt::format(R"(describer: scan_context
output: {{root: "{}/runs", progress: "off"}}
loop:
  policy: {{exclude_recent_s: 30.0, threshold: 0.3}}
  odometry: {{translation_noise: 0.0, yaw_noise_deg_per_m: 0.0}}
)",
                                         work.path().string());
  Configs configs;
  configs.kitti = work.write("kitti.yaml",
                             fmt::format("experiment: kitti\n{}dataset: {{format: kitti, root: {}, "
                                         "sequences: [\"00\"]}}\n",
                                         common, (shared / "data" / "kitti").string()));
  configs.bag =
      work.write("bag.yaml", fmt::format(R"(experiment: bag
{}dataset:
  format: rosbag
  root: {}
  sequences: [{}]
  sensor: {{model: hdl64e}}
  topics: {{points: /points, poses: /tf}}
)",
                                         common, bag.parent_path().string(), bag.stem().string()));
  return configs;
}

fs::path newest_run(const fs::path& folder) {
  fs::path newest;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (fs::is_directory(entry) && entry.path().filename().string() > newest.filename().string()) {
      newest = entry.path();
    }
  }
  return newest;
}

/// loops.csv as (query index, candidate index or -1, accepted, correct) per line, frame ids
/// replaced by their position among the sequence's frames: the KITTI folder numbers frames
/// by file (0 ... 4524), the bag by position (0 ... 33).
std::vector<std::string> closures(const fs::path& loops_csv) {
  std::istringstream text(testing::read_text(loops_csv));
  std::string line;
  std::getline(text, line);  // the header
  std::vector<std::vector<std::string>> rows;
  std::map<std::string, std::size_t> position;
  while (std::getline(text, line)) {
    std::vector<std::string> cells;
    std::stringstream cell_stream(line);
    for (std::string cell; std::getline(cell_stream, cell, ',');) cells.push_back(cell);
    position[cells.at(0)] = rows.size();
    rows.push_back(std::move(cells));
  }
  std::vector<std::string> out;
  for (const auto& cells : rows) {
    const std::string candidate =
        cells.at(2).empty() ? std::string("-") : std::to_string(position.at(cells.at(2)));
    out.push_back(fmt::format("{} {} {} d={} accepted={} correct={}", position.at(cells.at(0)),
                              candidate, cells.at(7), cells.at(3), cells.at(6), cells.back()));
  }
  return out;
}

TEST(RosbagCommands, DatasetInfoExportAndLoopReadTheBagAsTheKittiFolder) {
  std::string why;
  const auto bag = testing::written_recording(
      "write_ros1_bag.py", "--compression lz4 --layout ouster --poses tf", "kitti00.bag", why);
  if (!bag) LIDARPR_SKIP() << why;
  TempDir work;
  const Configs configs = write_configs(work, *testing::shared_dir(), *bag);

  auto result = testing::run_lidarpr(fmt::format("dataset info '{}'", configs.bag.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("(ROS 1 bag), 3 topics"));
  EXPECT_THAT(result.output, HasSubstr("sensor_msgs/PointCloud2 (ros1): 34 messages"));
  EXPECT_THAT(result.output, HasSubstr("tf2_msgs/TFMessage (ros1): 68 messages"));
  EXPECT_THAT(result.output, HasSubstr("frames        34 selected of 34 scan files"));
  EXPECT_THAT(result.output, HasSubstr("; ring; per-point time"));
  result = testing::run_lidarpr(fmt::format("dataset check '{}'", configs.bag.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("34 scans checked, 0 bad, "));

  // A sensor_to_base that is no pose is a config error naming the key (exit 1).
  result = testing::run_lidarpr(
      fmt::format("dataset info '{}' --set 'dataset.rosbag.sensor_to_base=[0, 0, 0, 0, 0, 0, 2]'",
                  configs.bag.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("dataset.rosbag.sensor_to_base"));
  EXPECT_THAT(result.output, HasSubstr("7 numbers x, y, z, qx, qy, qz, qw with a unit quaternion"));
  result = testing::run_lidarpr(
      fmt::format("dataset info '{}' --set dataset.topics.points=/imu", configs.bag.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("has no topic '/imu'; its topics: "));

  // The same points make the same Scan Context descriptors, bit for bit.
  for (const auto& [config, sequence] : {std::pair{configs.kitti, std::string("00")},
                                         std::pair{configs.bag, std::string("kitti00")}}) {
    result = testing::run_lidarpr(
        fmt::format("export '{}' --sequence {} --out '{}'", config.string(), sequence,
                    (work / ("bank_" + config.stem().string())).string()));
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  const auto kitti_bank = read_npy(work / "bank_kitti" / "descriptors.npy");
  const auto bag_bank = read_npy(work / "bank_bag" / "descriptors.npy");
  EXPECT_EQ(kitti_bank.shape, bag_bank.shape);
  EXPECT_TRUE(kitti_bank.bytes == bag_bank.bytes)
      << "the bag's descriptors differ from the folder's";

  result = testing::run_lidarpr(fmt::format("loop '{}' --sequence 00", configs.kitti.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = testing::run_lidarpr(fmt::format("loop '{}' --sequence kitti00", configs.bag.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("rosbag/kitti00: 34 scans at "));
  const auto from_kitti = closures(newest_run(work / "runs" / "kitti") / "loops.csv");
  const auto from_bag = closures(newest_run(work / "runs" / "bag") / "loops.csv");
  EXPECT_EQ(from_kitti, from_bag);
  std::size_t accepted = 0;
  for (const auto& row : from_bag) accepted += row.find("accepted=1") != std::string::npos;
  EXPECT_GE(accepted, 5u) << "the sample's real loops are found";
}

}  // namespace
}  // namespace lidarpr
