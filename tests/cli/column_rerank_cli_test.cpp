// The place model's column-shift re-ranking through the commands a user runs: export writes
// each frame's column signature beside the descriptors, eval re-ranks with it, and a
// projection whose columns are not azimuth is refused.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/tiny_experiment.h"
#include "core/npy.h"
#include "model/model_fixture.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

TEST(ColumnRerankCommands, ExportWritesTheSignaturesAndEvalReRanksWithThem) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto file = work.write("cs.yaml", fmt::format(R"(experiment: cs
seed: 7
output: {{root: "{0}/runs", progress: "off"}}
{2}projection:
  polar: {{height: 32, width: 64}}
model:
  backbone: "{1}"
  device: cpu
  head: {{type: mean_std}}
train: {{data: {{projection: polar}}}}
rerank: {{enabled: true}}
eval: {{regime: map, map: {{exclude_seconds: 3.0}}}}
)",
                                                      work.path().string(), backbone.string(),
                                                      testing::tiny_world(work.path())));
  ASSERT_EQ(testing::run_lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  const fs::path bank = work / "bank";
  auto result = testing::run_lidarpr(
      fmt::format("export '{}' --sequence 00 --out '{}'", file.string(), bank.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ASSERT_TRUE(fs::is_regular_file(bank / "rerank.npy"));
  const auto meta = nlohmann::json::parse(testing::read_text(bank / "meta.json"));
  EXPECT_EQ(meta["reranker"]["kind"], "column_shift");
  EXPECT_EQ(meta["reranker"]["parameters"]["sectors"], 60);
  EXPECT_EQ(meta["reranker"]["parameters"]["bands"], 4);
  // A row per frame: sectors x channels x bands.
  EXPECT_EQ(read_npy(bank / "rerank.npy").shape, (std::vector<std::int64_t>{30, 60 * 3 * 4}));

  result = testing::run_lidarpr(fmt::format("eval '{}' --bank '{}'", file.string(), bank.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  fs::path run;
  for (const auto& entry : fs::directory_iterator(work / "runs" / "cs")) {
    if (fs::exists(entry.path() / "metrics.json")) run = entry.path();
  }
  ASSERT_FALSE(run.empty());
  const auto metrics = nlohmann::json::parse(testing::read_text(run / "metrics.json"));
  EXPECT_THAT(metrics.dump(), HasSubstr("column_shift, 10 candidates"));
  // The second lap revisits the first, the same way: the aligned columns find it.
  EXPECT_GT(metrics["recall_at"]["1"].get<double>(), 0.5) << metrics.dump(2);

  // A BEV model's banks carry its rotation signatures; the front view is refused before
  // anything is described (its image does not turn with the yaw).
  result = testing::run_lidarpr(fmt::format("export '{}' --sequence 00 --projection bev --out '{}'",
                                            file.string(), (work / "bev").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(
      nlohmann::json::parse(testing::read_text(work / "bev" / "meta.json"))["reranker"]["kind"],
      "bev_rotation");
  result = testing::run_lidarpr(
      fmt::format("eval '{}' --bank '{}'", file.string(), (work / "bev").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = testing::run_lidarpr(fmt::format(
      "export '{}' --sequence 00 --projection front --set model.input_channels=3 --out '{}'",
      file.string(), (work / "front").string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("columns are azimuth (range, polar), not front"));
  EXPECT_FALSE(fs::exists(work / "front"));
}

}  // namespace
}  // namespace lidarpr
