// `lidarpr export` and `lidarpr eval <config>` without --bank, driven as a user would.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "bank/bank.h"
#include "config/experiment.h"
#include "core/atomic_file.h"
#include "core/build_features.h"
#include "core/checksum.h"
#include "describe/describe_fixture.h"
#include "model/model_fixture.h"
#include "model/place_model.h"
#include "support/test_support.h"

namespace lidarpr::describe {
namespace {

namespace fs = std::filesystem;
using lidarpr::testing::run_command;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

/// The only run folder under root/experiment.
fs::path only_run(const fs::path& root, const std::string& experiment) {
  fs::path found;
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(root / experiment)) {
    found = entry.path();
    ++count;
  }
  EXPECT_EQ(count, 1u) << (root / experiment);
  return found;
}

std::string lidarpr(const std::string& arguments) {
  return fmt::format("'{}' {}", lidarpr::testing::lidarpr_binary(), arguments);
}

TEST(DescribeCli, ExportThenEvaluateEqualsEvaluateFromTheModel) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  const auto yaml = work.write("describe.yaml", config::render_experiment(config));

  const auto exported = run_command(
      lidarpr(fmt::format("export '{}' --out '{}'", yaml.string(), (work / "bank").string())));
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_THAT(exported.output, HasSubstr("00: 30 frames"));
  const auto bank = bank::read_bank(work / "bank");
  EXPECT_EQ(bank.meta.describer, "dinov3-netvlad-bev-untrained-kmeans-00");

  const auto from_bank =
      run_command(lidarpr(fmt::format("eval '{}' --bank '{}' --set experiment=from_bank",
                                      yaml.string(), (work / "bank").string())));
  ASSERT_EQ(from_bank.exit_code, 0) << from_bank.output;
  const auto from_model =
      run_command(lidarpr(fmt::format("eval '{}' --set experiment=from_model --banks '{}'",
                                      yaml.string(), (work / "store").string())));
  ASSERT_EQ(from_model.exit_code, 0) << from_model.output;
  EXPECT_THAT(from_model.output, HasSubstr("intra 00: R@1 "));

  const auto a = only_run(work / "runs", "from_bank");
  const auto b = only_run(work / "runs", "from_model");
  for (const char* name : {"matches.csv", "pr_curve.csv"}) {
    EXPECT_EQ(read_file(a / name), read_file(b / name)) << name;
  }
  for (const char* name : {"metrics.json", "config.yaml", "log.txt"}) {
    EXPECT_TRUE(fs::is_regular_file(b / name)) << name;
  }
  for (const char* name : {"pr_curve.png", "trajectory.png"}) {
    EXPECT_EQ(fs::is_regular_file(b / name), build::kWithOpenCv) << name;
  }
  auto ma = nlohmann::json::parse(read_file(a / "metrics.json"));
  auto mb = nlohmann::json::parse(read_file(b / "metrics.json"));
  ma.erase("seconds");
  mb.erase("seconds");
  EXPECT_EQ(ma, mb);
  // --banks kept the computed bank for the next run.
  EXPECT_EQ(bank::read_bank(work / "store" / "00").descriptors.values, bank.descriptors.values);

  // Default export target: <run>/banks/<sequence>.
  const auto default_out = run_command(lidarpr(
      fmt::format("export '{}' --set experiment=exported --projection polar", yaml.string())));
  ASSERT_EQ(default_out.exit_code, 0) << default_out.output;
  const auto polar = bank::read_bank(only_run(work / "runs", "exported") / "banks" / "00");
  EXPECT_EQ(polar.meta.describer, "dinov3-netvlad-polar-untrained-kmeans-00");
}

TEST(DescribeCli, MissingCheckpointIsAUserErrorAndLeavesNoRun) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto config = testing::tiny_experiment(backbone, work.path());
  const auto yaml = work.write("describe.yaml", config::render_experiment(config));
  for (const char* command : {"export", "eval"}) {
    const auto result = run_command(lidarpr(fmt::format(
        "{} '{}' --checkpoint '{}'", command, yaml.string(), (work / "missing.ckpt").string())));
    EXPECT_EQ(result.exit_code, 1) << result.output;
    EXPECT_THAT(result.output, HasSubstr("missing.ckpt: no such file")) << command;
  }
  EXPECT_FALSE(fs::exists(work / "runs"));
}

TEST(DescribeCli, EveryModelFlagWorks) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  auto config = testing::tiny_experiment(backbone, work.path());
  config.model.head.type = model::HeadType::kGem;
  const auto checkpoint = work / "best";
  model::PlaceModel(config.model, config.seed).save_checkpoint(checkpoint);
  const auto yaml = work.write("describe.yaml", config::render_experiment(config));

  // Two sequences into one parent folder, from a checkpoint.
  const auto exported = run_command(
      lidarpr(fmt::format("export '{}' --sequence 00 --sequence 01 --checkpoint '{}' "
                          "--out '{}'",
                          yaml.string(), checkpoint.string(), (work / "banks").string())));
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  for (const char* name : {"00", "01"}) {
    const auto bank = bank::read_bank(work / "banks" / name);
    EXPECT_EQ(bank.meta.sequence, name);
    EXPECT_EQ(bank.meta.describer, "dinov3-gem-bev");
    EXPECT_EQ(bank.meta.checkpoint_checksum, hex64(checksum_file(checkpoint)));
  }

  // Inter regime from the model, database = 01, on the polar projection.
  const auto inter =
      run_command(lidarpr(fmt::format("eval '{}' --set experiment=inter --set eval.regime=inter "
                                      "--sequence 00 --sequence 01 --database-sequence 01 "
                                      "--projection polar --checkpoint '{}'",
                                      yaml.string(), checkpoint.string())));
  ASSERT_EQ(inter.exit_code, 0) << inter.output;
  const auto metrics =
      nlohmann::json::parse(read_file(only_run(work / "runs", "inter") / "metrics.json"));
  EXPECT_EQ(metrics["sequence"], "00");
  EXPECT_EQ(metrics["database_sequence"], "01");
  EXPECT_EQ(metrics["describer"], "dinov3-gem-polar");
}

TEST(DescribeCli, ContradictoryFlagsAreUserErrors) {
  TempDir work;
  const auto yaml =
      work.write("e.yaml", fmt::format("output: {{root: {}}}\n", (work / "runs").string()));
  const struct {
    std::string arguments;
    std::string message;
  } cases[] = {
      {fmt::format("eval '{}' --bank '{}' --checkpoint x", yaml.string(), (work / "b").string()),
       "--checkpoint is for evaluating the model (without --bank)"},
      {fmt::format("eval '{}' --bank '{}' --banks x", yaml.string(), (work / "b").string()),
       "--banks is for evaluating the model"},
      {fmt::format("eval '{}' --database-bank '{}'", yaml.string(), (work / "db").string()),
       "needs --bank (the query bank)"},
      {"eval", "lidarpr eval needs a config to compute descriptors with the model"},
  };
  for (const auto& c : cases) {
    const auto result = run_command(lidarpr(c.arguments));
    EXPECT_EQ(result.exit_code, 1) << c.arguments << "\n" << result.output;
    EXPECT_THAT(result.output, HasSubstr(c.message)) << c.arguments;
  }
  EXPECT_FALSE(fs::exists(work / "runs"));
}

TEST(DescribeCli, HelpListsTheFlags) {
  const auto exported = run_command(lidarpr("export --help"));
  EXPECT_EQ(exported.exit_code, 0);
  for (const char* flag : {"--checkpoint", "--sequence", "--projection", "--out", "--set"}) {
    EXPECT_THAT(exported.output, HasSubstr(flag));
  }
  const auto evaluated = run_command(lidarpr("eval --help"));
  EXPECT_EQ(evaluated.exit_code, 0);
  for (const char* flag : {"--bank", "--database-bank", "--checkpoint", "--projection",
                           "--sequence", "--database-sequence", "--banks"}) {
    EXPECT_THAT(evaluated.output, HasSubstr(flag));
  }
}

}  // namespace
}  // namespace lidarpr::describe
