// `lidarpr cache build|verify|preview` driven as a user would, on a tiny KITTI-layout
// dataset written by the test (3 synthetic scans, no poses).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "projection_test_util.h"

namespace lidarpr::projection {
namespace {

using ::testing::HasSubstr;

class CacheCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto velodyne = dir_.path() / "kitti/sequences/00/velodyne";
    std::filesystem::create_directories(velodyne);
    std::string times;
    for (int i = 0; i < 3; ++i) {
      const auto scan = test::random_scan(50 + static_cast<std::uint64_t>(i), 4000);
      std::ofstream out(velodyne / fmt_id(i), std::ios::binary);
      out.write(reinterpret_cast<const char*>(scan.points.data()),
                static_cast<std::streamsize>(scan.points.size() * sizeof(data::Point)));
      times += std::to_string(0.1 * i) + "\n";
    }
    dir_.write("kitti/sequences/00/times.txt", times);
    config_ = dir_.write(
        "cache.yaml",
        "dataset:\n  format: kitti\n  root: " + (dir_.path() / "kitti").string() +
            "\n  sequences: [\"00\"]\n"
            "cache:\n  root: " +
            (dir_.path() / "cache").string() +
            "\n"
            "output:\n  root: " +
            (dir_.path() / "runs").string() +
            "\n  progress: off\n"
            "projection:\n  bev: {height: 64, width: 64}\n  polar: {height: 64, width: 64}\n");
  }

  static std::string fmt_id(int i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.bin", i);
    return name;
  }

  testing::CommandResult lidarpr(const std::string& args) const {
    return testing::run_command(testing::lidarpr_binary() + " " + args);
  }

  testing::TempDir dir_;
  std::filesystem::path config_;
};

TEST_F(CacheCli, BuildVerifyPreview) {
  auto result = lidarpr("cache build " + config_.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("kitti/00: 3 frames, 3 computed, 0 reused"));

  result = lidarpr("cache verify " + config_.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("ok       kitti/00 bev: 3 frames"));
  EXPECT_THAT(result.output, HasSubstr("ok       kitti/00 front: 3 frames"));

  result = lidarpr("cache build " + config_.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("0 computed, 3 reused"));

  const auto png = dir_.path() / "preview.png";
  result = lidarpr("cache preview " + config_.string() + " --frame 2 --out " + png.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ASSERT_TRUE(std::filesystem::exists(png));
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");

  result = lidarpr("cache preview " + config_.string() + " --frame 7 --out " + png.string());
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("--frame 7: sequence kitti/00 has no frame with this id"));

  // A changed config is a different cache: verify reports it as not built.
  result = lidarpr("cache verify " + config_.string() + " --set projection.range.collision=max");
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output, HasSubstr("BAD      kitti/00 range: not built"));
  EXPECT_THAT(result.output, HasSubstr("ok       kitti/00 bev"));

  // A damaged record is reported, then repaired by build.
  std::filesystem::path bev_file;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path() / "cache/kitti-00")) {
    if (entry.path().filename().string().rfind("bev-", 0) == 0) bev_file = entry.path();
  }
  ASSERT_FALSE(bev_file.empty());
  {
    std::fstream file(bev_file, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(std::filesystem::file_size(bev_file) - 5000));
    file.write("garbage", 7);
  }
  result = lidarpr("cache verify " + config_.string());
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.output,
              HasSubstr("BAD      kitti/00 bev: 2 valid, 0 missing, 1 corrupt (indices 2)"));
  result = lidarpr("cache build " + config_.string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("1 computed, 2 reused"));
  EXPECT_EQ(lidarpr("cache verify " + config_.string()).exit_code, 0);
}

}  // namespace
}  // namespace lidarpr::projection
