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
  return testing::run_lidarpr(arguments);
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

TEST(Cli, MalformedSetIsACommandLineErrorAndFoldersAreNotConfigs) {
  testing::TempDir dir;
  const auto file = dir.write("exp.yaml", "seed: 3\n");
  const auto no_value = lidarpr(fmt::format("config show '{}' --set seed", file.string()));
  EXPECT_EQ(no_value.exit_code, 2) << no_value.output;
  EXPECT_THAT(no_value.output, HasSubstr("--set seed: expected key=value"));
  const auto bad_path = lidarpr(fmt::format("config show '{}' --set 'a..b=1'", file.string()));
  EXPECT_EQ(bad_path.exit_code, 2) << bad_path.output;
  // A well-formed --set with a bad value is a config error (1), as in a file.
  const auto bad_value = lidarpr(fmt::format("config show '{}' --set seed=abc", file.string()));
  EXPECT_EQ(bad_value.exit_code, 1) << bad_value.output;
  const auto folder = lidarpr(fmt::format("config show '{}'", dir.path().string()));
  EXPECT_EQ(folder.exit_code, 1) << folder.output;
  EXPECT_THAT(folder.output, HasSubstr("is a folder, not a file"));
}

TEST(Cli, EmptyConfigFilesAreNamedAndNonFiniteValuesRefused) {
  testing::TempDir dir;
  const auto empty = dir.write("empty.yaml", "# nothing here\n");
  const auto shown = lidarpr(fmt::format("config show '{}'", empty.string()));
  EXPECT_EQ(shown.exit_code, 0) << shown.output;
  EXPECT_THAT(shown.output,
              HasSubstr(fmt::format("config file {} is empty (no keys)", empty.string())));
  const auto infinite = dir.write("inf.yaml", "projection:\n  bev:\n    half_extent: 1e400\n");
  const auto refused = lidarpr(fmt::format("config show '{}'", infinite.string()));
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_THAT(
      refused.output,
      HasSubstr("projection.bev.half_extent: got a scalar '1e400', expected a finite number"));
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
