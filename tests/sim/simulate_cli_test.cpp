// `lidarpr simulate` driven as a user would. Skipped when the lidarpr binary has not been
// built (test_sim does not depend on the whole app).
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "support/test_support.h"

namespace lidarpr::sim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(SimulateCommand, WritesDatasetRunFolderAndPreviews) {
  if (!fs::exists(testing::lidarpr_binary())) LIDARPR_SKIP() << "lidarpr not built";
  testing::TempDir dir;
  const auto config = dir.write("sim.yaml", fmt::format(R"(experiment: sim
output: {{root: {0}/runs, progress: off}}
simulation:
  root: {0}/kitti
  sensor: vlp16
  trajectory: {{length: 100, laps: 1, max_frames: 3}}
)",
                                                        dir.path().string()));
  const auto result =
      testing::run_command(testing::lidarpr_binary() + " simulate " + config.string() +
                           " --preview " + (dir / "preview").string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(fs::exists(dir / "kitti/sequences/00/velodyne/000002.bin"));
  EXPECT_TRUE(fs::exists(dir / "kitti/sequences/01/velodyne/000002.bin"));
  EXPECT_TRUE(fs::exists(dir / "kitti/poses/01.txt"));
  EXPECT_TRUE(fs::exists(dir / "preview/sim_bev.png"));
  EXPECT_TRUE(fs::exists(dir / "preview/sim_range.png"));
  EXPECT_TRUE(fs::exists(dir / "runs/sim"));

  const auto bad = testing::run_command(testing::lidarpr_binary() + " simulate " + config.string() +
                                        " --set simulation.sensor=hdl65");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("simulation.sensor"));
  EXPECT_THAT(bad.output, HasSubstr("hdl65"));
}

}  // namespace
}  // namespace lidarpr::sim
