// `lidarpr train` driven as a user would: argument errors and the missing-cache error.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.h"

namespace lidarpr::train {
namespace {

using lidarpr::testing::lidarpr_binary;
using lidarpr::testing::run_command;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

TEST(TrainCommand, ArgumentErrors) {
  TempDir dir;
  auto result = run_command(lidarpr_binary() + " train");
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("needs a config file, or --resume <run dir>"));
  result =
      run_command(fmt::format("{} train --resume '{}'", lidarpr_binary(), dir.path().string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("not a run folder (no config.yaml in it)"));
  const auto config = dir.write("c.yaml", "experiment: t\n");
  result = run_command(fmt::format("{} train '{}' --resume '{}'", lidarpr_binary(), config.string(),
                                   dir.path().string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("give no config file and no --set"));
  result = run_command(fmt::format("{} train '{}' --set train.tuples.negative_distance_m=4",
                                   lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("train.tuples.negative_distance_m"));
  EXPECT_THAT(result.output, HasSubstr("greater than positive_distance_m"));

  // The keys of several training sequences, the validation session and point augmentation.
  const auto fails_with = [&](const std::string& sets, const std::string& message) {
    const auto r =
        run_command(fmt::format("{} train '{}' {}", lidarpr_binary(), config.string(), sets));
    EXPECT_EQ(r.exit_code, 1) << sets << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(message)) << sets;
  };
  fails_with("--set 'train.data.sequences=[\"00\", \"00\"]'", "no sequence listed twice");
  fails_with("--set 'train.data.sequences=[]'", "non-empty");
  fails_with("--set train.validation.sequence=00",
             "validation.sequence not among data.sequences (validating on training frames measures "
             "nothing)");
  fails_with("--set train.validation.sequence=01",
             "validation.sequence only with data.shared_frame: true");
  fails_with("--set train.augment.point_dropout=1", "train.augment.point_dropout");
  fails_with("--set train.augment.point_jitter_m=-0.1", "train.augment.point_jitter_m");
  fails_with("--set train.mining.bank_memory_mb=-1", "train.mining.bank_memory_mb");
  // A training sequence the dataset does not list is named before anything is opened.
  const auto listed =
      dir.write("l.yaml", fmt::format("experiment: t\noutput: {{root: '{}'}}\n"
                                      "dataset: {{root: '{}', sequences: ['00']}}\n"
                                      "train: {{data: {{sequences: ['00', '07']}}}}\n",
                                      (dir / "runs").string(), dir.path().string()));
  result = run_command(fmt::format("{} train '{}'", lidarpr_binary(), listed.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output,
              HasSubstr("train.data.sequences: '07' is not one of dataset.sequences [00]"));
}

TEST(TrainCommand, MissingCacheIsAClearError) {
  LIDARPR_REQUIRE_SHARED(shared);
  TempDir dir;
  const auto config = dir.write(
      "c.yaml",
      fmt::format("experiment: t\noutput: {{root: '{}'}}\ndataset: {{format: kitti, root: '{}', "
                  "sequences: ['00']}}\n"
                  "cache: {{root: '{}'}}\ntrain: {{data: {{sequences: ['00'], frames: 10}}}}\n",
                  (dir / "runs").string(), (shared / "data" / "kitti").string(),
                  (dir / "cache").string()));
  const auto result = run_command(fmt::format("{} train '{}'", lidarpr_binary(), config.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("opening the bev cache of kitti/00"));
  EXPECT_THAT(result.output, HasSubstr("lidarpr cache build"));
}

}  // namespace
}  // namespace lidarpr::train
