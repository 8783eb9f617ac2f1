// Drives the `lidarpr` executable as a user would: exit codes and the messages printed.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "support/test_support.h"

namespace lidarpr {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

testing::CommandResult lidarpr(const std::string& arguments) {
  return testing::run_command(fmt::format("'{}' {}", testing::lidarpr_binary(), arguments));
}

TEST(Cli, HelpListsWorkingSubcommands) {
  const auto result = lidarpr("--help");
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_THAT(result.output, HasSubstr("config"));
}

TEST(Cli, VersionNamesGitAndTorch) {
  const auto result = lidarpr("--version");
  EXPECT_EQ(result.exit_code, 0);
  EXPECT_THAT(result.output, HasSubstr("lidarpr 0."));
  EXPECT_THAT(result.output, HasSubstr("git "));
  EXPECT_THAT(result.output, HasSubstr("Torch "));
}

TEST(Cli, ConfigShowPrintsTheResolvedConfig) {
  testing::TempDir dir;
  const auto base = dir.write("base.yaml", "seed: 5\noutput: {root: runs}\n");
  const auto file = dir.write("exp.yaml", "base: base.yaml\nexperiment: bev\n");
  const auto result = lidarpr(fmt::format("config show '{}' --set seed=9", file.string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("experiment: \"bev\""));
  EXPECT_THAT(result.output, HasSubstr("seed: 9"));
  EXPECT_THAT(result.output, HasSubstr("root: \"runs\""));
  EXPECT_THAT(result.output, HasSubstr("progress_interval: 5"));  // defaults are filled in
}

TEST(Cli, UserErrorsAreOneClearLineAndExitOne) {
  testing::TempDir dir;
  const auto file = dir.write("exp.yaml", "outptu: {root: x}\n");
  const auto result = lidarpr(fmt::format("config show '{}'", file.string()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_EQ(
      result.output,
      fmt::format("error: {}:1:1: outptu: unknown key; did you mean 'output'?\n", file.string()));
  const auto missing = lidarpr("config show /no/such/file.yaml");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.output, HasSubstr("error: config file '/no/such/file.yaml' does not exist"));
  EXPECT_THAT(missing.output, Not(HasSubstr("internal error")));
}

TEST(Cli, BadCommandLinesExitTwo) {
  EXPECT_EQ(lidarpr("frobnicate").exit_code, 2);
  EXPECT_EQ(lidarpr("config keys --format html").exit_code, 2);
}

TEST(Cli, ConfigKeysListsEveryKeyAndRendersMarkdown) {
  const auto text = lidarpr("config keys");
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_THAT(text.output, HasSubstr("output.log_level"));
  const auto markdown = lidarpr("config keys --format markdown");
  ASSERT_EQ(markdown.exit_code, 0);
  EXPECT_THAT(markdown.output, HasSubstr("| key | type | default | description |"));
  EXPECT_THAT(markdown.output, HasSubstr("| `seed` | int >= 0 | `1024` |"));
}

}  // namespace
}  // namespace lidarpr

namespace lidarpr {
namespace {

TEST(Cli, CommittedConfigReferenceMatchesTheBinary) {
  const auto reference = testing::source_dir() / "docs" / "config-reference.md";
  const auto keys = lidarpr("config keys --format markdown");
  ASSERT_EQ(keys.exit_code, 0);
  std::ifstream in(reference);
  ASSERT_TRUE(in) << reference << " is missing: run scripts/gen_config_reference.sh";
  std::stringstream content;
  content << in.rdbuf();
  EXPECT_THAT(content.str(), HasSubstr(keys.output))
      << reference << " is out of date: run scripts/gen_config_reference.sh";
}

}  // namespace
}  // namespace lidarpr
