// The Scan Context baseline through the commands a user runs: export writes a bank with
// its re-ranking data, eval (from the bank or from the config) re-ranks, and the options of
// the place model are refused for it.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/tiny_experiment.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

std::string experiment(const fs::path& work) {
  return fmt::format(R"(experiment: sc
describer: scan_context
output: {{root: "{0}/runs", progress: "off"}}
{1}eval: {{regime: map, map: {{exclude_seconds: 3.0}}}}
)",
                     work.string(), testing::tiny_world(work));
}

TEST(ScanContextCommands, ExportAndEvalReRankWithTheScanContextDistance) {
  TempDir work;
  const auto file = work.write("sc.yaml", experiment(work.path()));
  ASSERT_EQ(testing::run_lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  const fs::path bank = work / "bank";
  auto result = testing::run_lidarpr(
      fmt::format("export '{}' --sequence 00 --out '{}'", file.string(), bank.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("00: 30 frames, D = 20, scan_context-20x60"));
  ASSERT_TRUE(fs::is_regular_file(bank / "rerank.npy"));
  const auto meta = nlohmann::json::parse(testing::read_text(bank / "meta.json"));
  EXPECT_EQ(meta["reranker"]["kind"], "scan_context");
  EXPECT_EQ(meta["reranker"]["parameters"]["candidates"], 10);
  EXPECT_EQ(meta["normalizable"], false);

  result = testing::run_lidarpr(fmt::format("eval '{}' --bank '{}'", file.string(), bank.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("R@1 "));
  // The second lap revisits the first: Scan Context finds them.
  fs::path run;
  for (const auto& entry : fs::directory_iterator(work / "runs" / "sc")) {
    if (fs::exists(entry.path() / "metrics.json")) run = entry.path();
  }
  ASSERT_FALSE(run.empty());
  const auto metrics = nlohmann::json::parse(testing::read_text(run / "metrics.json"));
  EXPECT_EQ(metrics["describer"], "scan_context-20x60");
  EXPECT_THAT(metrics.dump(), HasSubstr("scan_context, 10 candidates"));
  EXPECT_GT(metrics["recall_at"]["1"].get<double>(), 0.5) << metrics.dump(2);

  // `eval <config>` describes with the baseline itself; a checkpoint is refused.
  result = testing::run_lidarpr(fmt::format("eval '{}' --sequence 01", file.string()));
  EXPECT_EQ(result.exit_code, 0) << result.output;
  result = testing::run_lidarpr(fmt::format("export '{}' --sequence 00 --checkpoint x --out '{}'",
                                            file.string(), (work / "other").string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("describer: scan_context is training-free"));
}

fs::path newest_loop_run(const fs::path& runs) {
  fs::path newest;
  for (const auto& entry : fs::directory_iterator(runs)) {
    if (fs::exists(entry.path() / "metrics.json") && fs::exists(entry.path() / "loops.csv") &&
        (newest.empty() || entry.path().filename() > newest.filename())) {
      newest = entry.path();
    }
  }
  return newest;
}

// `lidarpr loop` with Scan Context as the online describer: one policy, one report for the
// baseline and the learned models; its exported bank is a map of it.
TEST(ScanContextCommands, LoopReplaysWithItAndLoadsItsExportedBankAsAMap) {
  TempDir work;
  const auto file = work.write("sc.yaml", experiment(work.path()) + R"(loop:
  policy: {exclude_recent_s: 3.0, radius_m: 10.0}
  odometry: {translation_noise: 0.02, yaw_noise_deg_per_m: 0.05}
)");
  ASSERT_EQ(testing::run_lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  auto result =
      testing::run_lidarpr(fmt::format("loop calibrate '{}' --sequence 01", file.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto calibration =
      nlohmann::json::parse(testing::read_text(work / "runs" / "sc" / "loop_threshold.json"));
  EXPECT_EQ(calibration["describer"]["name"], "scan_context-20x60");
  const double threshold = calibration["threshold"].get<double>();
  EXPECT_GT(threshold, 0.0);
  EXPECT_LT(threshold, 2.0);  // a Scan Context distance, not a squared L2 of unit vectors

  result = testing::run_lidarpr(fmt::format(
      "loop '{}' --sequence 00 --set loop.policy.verification.method=fast_gicp", file.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("kitti/00: 30 scans at "));
  const auto run = newest_loop_run(work / "runs" / "sc");
  const auto metrics = nlohmann::json::parse(testing::read_text(run / "metrics.json"));
  EXPECT_EQ(metrics["describer"]["name"], "scan_context-20x60");
  EXPECT_GT(metrics["true_positives"].get<int>(), 0) << metrics.dump(2);

  const fs::path bank = work / "bank";
  ASSERT_EQ(testing::run_lidarpr(
                fmt::format("export '{}' --sequence 00 --out '{}'", file.string(), bank.string()))
                .exit_code,
            0);
  result = testing::run_lidarpr(
      fmt::format("loop '{}' --sequence 01 --map '{}'", file.string(), bank.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto across = nlohmann::json::parse(
      testing::read_text(newest_loop_run(work / "runs" / "sc") / "metrics.json"));
  EXPECT_EQ(across["map_entries_loaded"], 30);
  EXPECT_GT(across["true_positives"].get<int>(), 0) << across.dump(2);

  result =
      testing::run_lidarpr(fmt::format("loop '{}' --sequence 00 --checkpoint x.pt", file.string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("describer: scan_context is training-free"));
}

}  // namespace
}  // namespace lidarpr
