// Every shipped config resolves: configs/ and experiments/ parse, their `base:` files
// exist, and every key is valid (what `lidarpr config show` checks).

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "support/test_support.h"

namespace lidarpr {
namespace {

std::vector<std::filesystem::path> shipped_configs() {
  std::vector<std::filesystem::path> files;
  for (const char* folder : {"configs", "experiments"}) {
    for (const auto& entry :
         std::filesystem::recursive_directory_iterator(testing::source_dir() / folder)) {
      if (entry.path().extension() == ".yaml") files.push_back(entry.path());
    }
  }
  return files;
}

TEST(ShippedConfigs, EveryConfigResolves) {
  const auto files = shipped_configs();
  ASSERT_GE(files.size(), 20u);  // quickstart, datasets, projections, heads, paper experiments
  for (const auto& file : files) {
    for (const char* variant : {"PROJECTION=bev HEAD=netvlad", "PROJECTION=front HEAD=mean_std"}) {
      const auto result = testing::run_command(fmt::format(
          "env {} '{}' config show '{}'", variant, testing::lidarpr_binary(), file.string()));
      EXPECT_EQ(result.exit_code, 0) << file << " (" << variant << "):\n" << result.output;
    }
  }
}

TEST(ShippedConfigs, PaperTrainingUsesTheFirst3000FramesOfKitti00) {
  const auto result = testing::run_command(fmt::format(
      "'{}' config show '{}'", testing::lidarpr_binary(),
      (testing::source_dir() / "experiments/paper/train_kitti00_polar_netvlad.yaml").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("sequences: [\"00\"]"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("last: 2999"), std::string::npos);
  EXPECT_NE(result.output.find("projection: \"polar\""), std::string::npos);
  EXPECT_NE(result.output.find("clusters: 32"), std::string::npos);
}

}  // namespace
}  // namespace lidarpr
