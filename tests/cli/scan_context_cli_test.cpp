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

}  // namespace
}  // namespace lidarpr
