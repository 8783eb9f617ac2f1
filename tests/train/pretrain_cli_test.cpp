// `lidarpr pretrain` driven as a user would: a small simulated world, the written backbone
// and its provenance, reuse while the inputs stay, retraining when they change, and the
// errors of bad settings.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/checksum.h"
#include "support/test_support.h"
#include "tiny_model.h"

namespace lidarpr::train {
namespace {

using lidarpr::testing::lidarpr_binary;
using lidarpr::testing::run_command;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

/// A world of two sessions on a short loop (VLP-16, small images) and a pretraining config
/// naming it; returns the pretraining config.
std::filesystem::path write_configs(const TempDir& dir, const std::filesystem::path& backbone) {
  const std::string images =
      "projection: {bev: {height: 32, width: 32}, polar: {height: 32, width: 32}, "
      "range: {height: 16, width: 64, native_width: 64}, "
      "front: {height: 16, width: 32, native_width: 32}}\n";
  dir.write(
      "world.yaml",
      fmt::format("experiment: world\nseed: 5\noutput: {{root: '{0}/runs', progress: off}}\n"
                  "simulation: {{root: '{0}/sim', sensor: vlp16, trajectory: {{length: 50, "
                  "laps: 1}}, sessions: [{{name: '00'}}, {{name: '01', lateral_offset: "
                  "3.5, change: 0.3}}]}}\n"
                  "dataset: {{format: kitti, root: '{0}/sim', sequences: ['00', '01'], "
                  "sensor: {{model: vlp16}}}}\n"
                  "cache: {{root: '{0}/cache'}}\ntrain: {{data: {{shared_frame: true}}}}\n{1}",
                  dir.path().string(), images));
  return dir.write(
      "pretrain.yaml",
      fmt::format("experiment: pre\noutput: {{root: '{0}/runs', progress: off}}\n"
                  "model: {{backbone: '{1}', device: cpu, head: {{type: mean_std}}}}\n"
                  "pretrain: {{worlds: ['{0}/world.yaml'], output: '{0}/out/pretrained.pt', "
                  "steps: 4, batch_pairs: 4, projections: [range, bev]}}\n{2}",
                  dir.path().string(), backbone.string(), images));
}

TEST(PretrainCommand, WritesTheBackboneReusesItAndRetrainsOnAChange) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  TempDir dir;
  const auto config = write_configs(dir, backbone);
  const auto pretrain = [&](const std::string& extra) {
    return run_command(
        fmt::format("{} pretrain '{}' {}", lidarpr_binary(), config.string(), extra));
  };
  const auto first = pretrain("");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_THAT(first.output, HasSubstr("for 4 steps"));
  EXPECT_THAT(first.output, HasSubstr("on 2 pools"));  // range and bev of one world
  const auto file = dir.path() / "out" / "pretrained.pt";
  ASSERT_TRUE(std::filesystem::exists(file));
  const auto written = checksum_file(file);

  // The file loads as a backbone and tells what made it.
  const auto info = run_command(fmt::format("{} model info '{}' --set model.backbone='{}'",
                                            lidarpr_binary(), config.string(), file.string()));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_THAT(info.output, HasSubstr("arch        tiny"));
  EXPECT_THAT(info.output, HasSubstr("identity"));
  EXPECT_THAT(info.output, HasSubstr("world: seed 5, kitti/00 (25 frames"));
  EXPECT_THAT(info.output, HasSubstr("projections   range bev"));

  const auto second = pretrain("");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_THAT(second.output, HasSubstr("is up to date"));
  EXPECT_EQ(checksum_file(file), written);

  // A key of the pretraining, and a key of the world given on the command line (it
  // applies to the world configs too), each make it pretrain again.
  const auto more_steps = pretrain("--set pretrain.steps=5");
  ASSERT_EQ(more_steps.exit_code, 0) << more_steps.output;
  EXPECT_THAT(more_steps.output, Not(HasSubstr("is up to date")));
  EXPECT_THAT(more_steps.output, HasSubstr("made from other inputs"));
  EXPECT_NE(checksum_file(file), written);
  const auto other_tuples =
      pretrain("--set pretrain.steps=5 --set train.tuples.positive_distance_m=6");
  ASSERT_EQ(other_tuples.exit_code, 0) << other_tuples.output;
  EXPECT_THAT(other_tuples.output, Not(HasSubstr("is up to date")));
  const auto forced =
      pretrain("--set pretrain.steps=5 --set train.tuples.positive_distance_m=6 --force");
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_THAT(forced.output, HasSubstr("for 5 steps"));
}

TEST(PretrainCommand, BadSettingsAreNamed) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone);
  TempDir dir;
  const auto config = write_configs(dir, backbone);
  const auto fails_with = [&](const std::string& sets, const std::string& message) {
    const auto r =
        run_command(fmt::format("{} pretrain '{}' {}", lidarpr_binary(), config.string(), sets));
    EXPECT_EQ(r.exit_code, 1) << sets << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(message)) << sets;
  };
  fails_with("--set 'pretrain.worlds=[]'", "pretrain.worlds is empty");
  fails_with("--set 'pretrain.worlds=[nowhere.yaml]'",
             "pretrain.worlds[0] = 'nowhere.yaml': no such file");
  fails_with("--set model.head.type=netvlad", "cannot use model.head.type 'netvlad'");
  fails_with("--set 'pretrain.projections=[bev, bev]'", "pretrain.projections");
  fails_with("--set 'pretrain.projections=[side]'", "each one of bev, polar, range, front");
  fails_with("--set model.backbone=missing.pt", "model.backbone 'missing.pt'");
  fails_with("--set pretrain.batch_pairs=1", "pretrain.batch_pairs");
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out" / "pretrained.pt"));
  // A file that pretraining did not write is never replaced without --force, and the
  // starting weights never.
  fails_with(fmt::format("--set pretrain.output='{}'", backbone.string()),
             "is model.backbone, the starting weights");
  const auto foreign = dir.write("out/mine.pt", "not a backbone");
  fails_with(fmt::format("--set pretrain.output='{}'", foreign.string()),
             "exists and was not written by lidarpr pretrain");
  EXPECT_EQ(lidarpr::testing::read_text(foreign), "not a backbone");
}

}  // namespace
}  // namespace lidarpr::train
