// `lidarpr eval --bank` and `lidarpr eval-batch`, driven as a user would.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "eval/bank.h"
#include "eval/eval_fixtures.h"
#include "support/test_support.h"

namespace lidarpr::eval {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

/// The only run folder under root/experiment.
fs::path only_run(const fs::path& root, const std::string& experiment) {
  fs::path found;
  for (const auto& entry : fs::directory_iterator(root / experiment)) found = entry.path();
  return found;
}

TEST(EvalCli, EvaluatesABank) {
  lidarpr::testing::TempDir tmp;
  write_bank(tmp / "bank", testing::make_bank({}));
  const auto config = tmp.write("eval.yaml", fmt::format("experiment: cli\n"
                                                         "output: {{root: {}, progress: off}}\n"
                                                         "eval:\n"
                                                         "  intra:\n"
                                                         "    split: {{synthetic: 200}}\n",
                                                         (tmp / "runs").string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval '{}' --bank '{}'", lidarpr::testing::lidarpr_binary(), config.string(),
                  (tmp / "bank").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("intra synthetic: R@1 "));
  EXPECT_THAT(result.output, HasSubstr("loop_closure: max-F1"));
  const fs::path run = only_run(tmp / "runs", "cli");
  for (const char* name : {"config.yaml", "metrics.json", "matches.csv", "pr_curve.csv",
                           "pr_curve.png", "trajectory.png"}) {
    EXPECT_TRUE(fs::exists(run / name)) << name;
  }
  const auto metrics = nlohmann::json::parse(read_file(run / "metrics.json"));
  EXPECT_EQ(metrics["database_size"], 200);
  EXPECT_EQ(metrics["queries"], 200);
  EXPECT_EQ(metrics["descriptor_dimension"], 16);
  const std::string matches = read_file(run / "matches.csv");
  EXPECT_EQ(std::count(matches.begin(), matches.end(), '\n'), 201);
  EXPECT_THAT(matches, HasSubstr("query_id,match_id,distance,correct"));
}

TEST(EvalCli, MissingBankIsAUserError) {
  lidarpr::testing::TempDir tmp;
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval --bank '{}' --set output.root={}", lidarpr::testing::lidarpr_binary(),
                  (tmp / "nothing").string(), (tmp / "runs").string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("reading descriptor bank"));
  EXPECT_FALSE(fs::exists(tmp / "runs"));  // no run folder for a failed start
}

TEST(EvalCli, BatchWithAMissingBankFinishesTheOthers) {
  lidarpr::testing::TempDir tmp;
  write_bank(tmp / "bank", testing::make_bank({}));
  const auto config =
      tmp.write("batch.yaml", fmt::format("experiment: batch\n"
                                          "output: {{root: {0}/runs, progress: off}}\n"
                                          "eval:\n"
                                          "  plots: false\n"
                                          "  map: {{exclude_seconds: 3}}\n"
                                          "  batch:\n"
                                          "    - {{name: good, bank: {0}/bank, regime: map,"
                                          " published: {{recall_at_1: 0.5}}}}\n"
                                          "    - {{name: gone, bank: {0}/missing_bank}}\n",
                                          tmp.path().string()));
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval-batch '{}'", lidarpr::testing::lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("1 of 2 batch entries failed (gone)"));
  EXPECT_THAT(result.output, HasSubstr("| good | "));
  const fs::path run = only_run(tmp / "runs", "batch");
  EXPECT_TRUE(fs::exists(run / "summary.md"));
  EXPECT_TRUE(fs::exists(run / "summary.tex"));
  EXPECT_TRUE(fs::exists(run / "entries" / "good" / "metrics.json"));
}

TEST(EvalCli, BatchEntryRegimeTypoIsAConfigError) {
  lidarpr::testing::TempDir tmp;
  const auto config = tmp.write("batch.yaml",
                                "eval:\n"
                                "  batch:\n"
                                "    - {name: a, bank: x, regime: intr}\n"
                                "    - {name: b, bank: x, regime: intra, database_bank: y}\n");
  const auto result = lidarpr::testing::run_command(
      fmt::format("'{}' eval-batch '{}'", lidarpr::testing::lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("eval.batch[0].regime"));
  EXPECT_THAT(result.output, HasSubstr("one of , intra, inter, time_window, map"));
  EXPECT_THAT(result.output, HasSubstr("eval.batch[1].database_bank"));
}

}  // namespace
}  // namespace lidarpr::eval
