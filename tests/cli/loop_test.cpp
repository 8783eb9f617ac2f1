// `lidarpr loop` and `lidarpr loop calibrate`, driven as a user would, on a tiny simulated
// KITTI world (VLP-16, sessions 00 and 01 of two 75 m laps) with the tiny backbone.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/tiny_experiment.h"
#include "model/model_fixture.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

testing::CommandResult lidarpr(const std::string& arguments) {
  return testing::run_lidarpr(arguments);
}

std::string experiment(const fs::path& work, const fs::path& backbone) {
  return fmt::format(R"(experiment: loops
seed: 7
output: {{root: "{0}/runs", progress: "off"}}
{2}projection:
  bev: {{height: 32, width: 32, extent: fixed, half_extent: 40.0}}
model:
  backbone: "{1}"
  device: cpu
  head: {{type: mean_std}}
train: {{data: {{projection: bev}}}}
loop:
  policy: {{exclude_recent_s: 3.0, radius_m: 10.0}}
  odometry: {{translation_noise: 0.02, yaw_noise_deg_per_m: 0.05}}
)",
                     work.string(), backbone.string(), testing::tiny_world(work));
}

fs::path newest_run(const fs::path& runs) {
  fs::path newest;
  for (const auto& entry : fs::directory_iterator(runs)) {
    if (fs::exists(entry.path() / "metrics.json") || fs::exists(entry.path() / "threshold.json")) {
      if (newest.empty() || entry.path().filename() > newest.filename()) newest = entry.path();
    }
  }
  return newest;
}

std::size_t lines(const fs::path& file) {
  std::ifstream in(file);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST(LoopCommand, ReplaysCalibratesAndReusesItsMap) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto file = work.write("loops.yaml", experiment(work.path(), backbone));
  ASSERT_EQ(lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  const fs::path runs = work / "runs" / "loops";

  // No threshold yet: a clear error naming the file and the command that writes it.
  auto result = lidarpr(fmt::format("loop '{}' --sequence 00", file.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("lidarpr loop calibrate"));
  EXPECT_EQ(lidarpr(fmt::format("loop '{}'", file.string())).exit_code, 2);

  // Calibrate on session 01, then replay 00 with that threshold.
  result = lidarpr(fmt::format("loop calibrate '{}' --sequence 01", file.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("calibrated on kitti/01 (30 scans): threshold "));
  const auto threshold_file = runs / "loop_threshold.json";
  ASSERT_TRUE(fs::is_regular_file(threshold_file));
  const auto calibration = nlohmann::json::parse(testing::read_text(threshold_file));
  EXPECT_EQ(calibration["format"], "lidarpr-loop-threshold");
  EXPECT_EQ(calibration["describer"]["name"], "dinov3-mean_std-bev-untrained");

  result = lidarpr(fmt::format("loop '{}' --sequence 00 --save-map", file.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("kitti/00: 30 scans at "));
  const fs::path run = newest_run(runs);
  for (const char* name : {"loops.csv", "latency.csv", "metrics.json", "trajectory.png"}) {
    EXPECT_TRUE(fs::is_regular_file(run / name)) << name;
  }
  EXPECT_EQ(lines(run / "loops.csv"), 31u);
  EXPECT_EQ(lines(run / "latency.csv"), 31u);
  const auto metrics = nlohmann::json::parse(testing::read_text(run / "metrics.json"));
  EXPECT_EQ(metrics["scans"], 30);
  EXPECT_EQ(metrics["threshold"], calibration["threshold"]);
  const int tp = metrics["true_positives"], fp = metrics["false_positives"];
  const int fn = metrics["false_negatives"], tn = metrics["true_negatives"];
  EXPECT_EQ(tp + fp + fn + tn, 30);
  EXPECT_GT(tp, 0);  // the second lap revisits the first
  EXPECT_GT(metrics["latency"]["total"]["p95_ms"].get<double>(), 0.0);
  ASSERT_TRUE(fs::is_regular_file(run / "map" / "descriptors.npy"));
  EXPECT_TRUE(fs::is_regular_file(run / "map" / "ground_truth_poses.npy"));

  // The saved map is the next replay's start: session 01 closes loops with session 00.
  result = lidarpr(
      fmt::format("loop '{}' --sequence 01 --map '{}'", file.string(), (run / "map").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto across = nlohmann::json::parse(testing::read_text(newest_run(runs) / "metrics.json"));
  EXPECT_EQ(across["map_entries_loaded"], 30);
  EXPECT_GT(across["true_positives"].get<int>(), 0);

  // A bank written offline by `lidarpr export` (same model, same settings) is a map too.
  const fs::path exported = work / "exported";
  result = lidarpr(
      fmt::format("export '{}' --sequence 00 --out '{}'", file.string(), exported.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result =
      lidarpr(fmt::format("loop '{}' --sequence 01 --map '{}'", file.string(), exported.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto offline = nlohmann::json::parse(testing::read_text(newest_run(runs) / "metrics.json"));
  EXPECT_EQ(offline["map_entries_loaded"], 30);
  EXPECT_GT(offline["true_positives"].get<int>(), 0);

  // Another model's threshold or map is refused.
  result = lidarpr(
      fmt::format("loop '{}' --sequence 00 --set projection.bev.half_extent=30", file.string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("was calibrated for another model"));
  result = lidarpr(fmt::format(
      "loop '{}' --sequence 00 --set projection.bev.half_extent=30 --set loop.policy.threshold=0.5 "
      "--map '{}'",
      file.string(), (run / "map").string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("was made by another model"));
}

}  // namespace
}  // namespace lidarpr
