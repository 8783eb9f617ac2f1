#include "core/run_directory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>

#include "core/atomic_file.h"
#include "core/error.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

using ::testing::HasSubstr;

TEST(RunDirectory, NamesRunsByExperimentAndTime) {
  testing::TempDir dir;
  const auto run = create_run_directory(dir / "outputs", "kitti_bev");
  EXPECT_TRUE(std::filesystem::is_directory(run));
  EXPECT_EQ(run.parent_path(), dir / "outputs" / "kitti_bev");
  EXPECT_TRUE(std::regex_match(run.filename().string(), std::regex(R"(\d{8}-\d{6})")))
      << run.filename();
}

TEST(RunDirectory, NeverReusesAnExistingRun) {
  testing::TempDir dir;
  const auto when = std::chrono::system_clock::now();
  const auto first = create_run_directory(dir.path(), "exp", when);
  atomic_write_file(first / "metrics.json", "{}");
  const auto second = create_run_directory(dir.path(), "exp", when);
  const auto third = create_run_directory(dir.path(), "exp", when);
  EXPECT_NE(first, second);
  EXPECT_EQ(second.filename().string(), first.filename().string() + "-2");
  EXPECT_EQ(third.filename().string(), first.filename().string() + "-3");
  EXPECT_EQ(read_file(first / "metrics.json"), "{}");
}

TEST(RunDirectory, RejectsNamesThatEscapeTheRoot) {
  testing::TempDir dir;
  for (const std::string bad : {"", "..", "a/b"}) {
    try {
      create_run_directory(dir.path(), bad);
      FAIL() << "accepted '" << bad << "'";
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr("experiment name"));
    }
  }
}

}  // namespace
}  // namespace lidarpr
