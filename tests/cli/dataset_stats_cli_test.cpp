// `lidarpr dataset stats` as a user runs it: the per-sequence table, the comparison with a
// KS statistic per distribution, the JSON file, and clear errors for bad arguments.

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

std::string world_config(const fs::path& work) {
  return "output: {progress: \"off\"}\n" + testing::tiny_world(work);
}

TEST(DatasetStats, TablesJsonAndAComparisonWithKs) {
  TempDir work;
  const auto file = work.write("world.yaml", world_config(work.path()));
  ASSERT_EQ(testing::run_lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  const fs::path json = work / "out" / "stats.json";
  auto result = testing::run_lidarpr(
      fmt::format("dataset stats '{}' --frames 6 --compare '{}' --compare-sequence 01 --json '{}'",
                  file.string(), file.string(), json.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr(file.string() + "\nstatistic"));  // each table is named
  EXPECT_THAT(result.output, HasSubstr("kitti/00 (6 scans)"));
  EXPECT_THAT(result.output, HasSubstr("all (12 scans)"));
  EXPECT_THAT(result.output, HasSubstr("share of BEV pixels occupied"));
  EXPECT_THAT(result.output, HasSubstr("KS"));

  const auto report = nlohmann::json::parse(testing::read_text(json));
  ASSERT_EQ(report["datasets"].size(), 2u);
  const auto& a = report["datasets"][0];
  EXPECT_EQ(a["sequences"].size(), 2u);
  EXPECT_EQ(a["all"]["scans"], 12);
  const auto& points = a["sequences"][0]["statistics"]["points"];
  EXPECT_EQ(points["count"], 6);
  // A VLP-16 revolution of 16 x 2000 rays, most of which return.
  EXPECT_GT(points["mean"].get<double>(), 15000);
  EXPECT_LT(points["mean"].get<double>(), 32000);
  const auto& occupancy = a["all"]["statistics"]["bev_occupancy"]["mean"];
  EXPECT_GT(occupancy.get<double>(), 0.0);
  EXPECT_LT(occupancy.get<double>(), 0.5);
  // The compared dataset is sequence 01 only: a subset of the first, so KS is small but > 0.
  const auto& b = report["datasets"][1];
  EXPECT_EQ(b["all"]["scans"], 6);
  for (const char* key : {"roi_z", "roi_intensity", "bev_curvature", "points"}) {
    const double ks = report["ks"][key].get<double>();
    EXPECT_GE(ks, 0.0) << key;
    EXPECT_LT(ks, 0.5) << key;
  }

  // Compared with itself, every distribution is the same: KS 0.
  result =
      testing::run_lidarpr(fmt::format("dataset stats '{}' --frames 4 --compare '{}' --json '{}'",
                                       file.string(), file.string(), json.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const auto same = nlohmann::json::parse(testing::read_text(json));
  for (const auto& [key, ks] : same["ks"].items()) EXPECT_EQ(ks.get<double>(), 0.0) << key;
}

TEST(DatasetStats, BadArgumentsAreNamed) {
  TempDir work;
  const auto file = work.write("world.yaml", world_config(work.path()));
  ASSERT_EQ(testing::run_lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  auto result = testing::run_lidarpr(fmt::format("dataset stats '{}' --compare '{}'", file.string(),
                                                 (work / "missing.yaml").string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("missing.yaml"));
  result = testing::run_lidarpr(fmt::format("dataset stats '{}' --sequence 07", file.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("07"));
  result = testing::run_lidarpr(fmt::format("dataset stats '{}' --image-size 1", file.string()));
  EXPECT_EQ(result.exit_code, 2) << result.output;
}

}  // namespace
}  // namespace lidarpr
