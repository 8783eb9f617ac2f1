// `lidarpr run`, driven as a user would: a tiny simulated KITTI world (VLP-16, two sessions
// of 30 frames), the tiny random-init backbone, 32 x 32 BEV tensors and one epoch, so the
// whole pipeline runs in seconds. Checks what runs, what is skipped and why, and the exit
// codes.

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/tiny_experiment.h"
#include "model/model_fixture.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::TempDir;
using testing::tiny_experiment;

testing::CommandResult lidarpr(const std::string& arguments) {
  return testing::run_lidarpr(arguments);
}

/// The line `lidarpr run` printed for `stage`.
std::string stage_line(const std::string& output, const std::string& stage) {
  const auto at = output.find("] " + stage + ": ");
  if (at == std::string::npos) return "(no line for " + stage + ")";
  const auto begin = output.rfind('[', at);
  return output.substr(begin, output.find('\n', at) - begin);
}

std::size_t count_runs(const fs::path& folder) {
  std::size_t count = 0;
  if (!fs::is_directory(folder)) return 0;
  for (const auto& entry : fs::directory_iterator(folder))
    count += fs::is_regular_file(entry.path() / "config.yaml");
  return count;
}

TEST(RunCommand, StageNamesAreCheckedWithSuggestions) {
  TempDir dir;
  const auto file = dir.write("exp.yaml", "run: {stages: [cache, trian]}\n");
  auto result = lidarpr(fmt::format("run '{}'", file.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output,
              HasSubstr("run.stages[1]: got 'trian', expected one of cache, train, export, eval "
                        "(did you mean 'train'?)"));
  const auto order = dir.write("order.yaml", "run: {stages: [train, cache]}\n");
  result = lidarpr(fmt::format("run '{}'", order.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output,
              HasSubstr("expected each stage once, in the order cache, train, export, eval"));
  const auto no_export = dir.write("eval.yaml", "run: {stages: [cache, eval]}\n");
  result = lidarpr(fmt::format("run '{}'", no_export.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("export before eval"));

  const auto good = dir.write("good.yaml", "run: {stages: [cache]}\n");
  result = lidarpr(fmt::format("run '{}' --only evl", good.string()));
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_THAT(
      result.output,
      HasSubstr("'evl' is not a stage (one of cache, train, export, eval); did you mean 'eval'?"));
  result = lidarpr(fmt::format("run '{}' --only train", good.string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output, HasSubstr("--only train: not among the stages of"));
  EXPECT_EQ(lidarpr("run").exit_code, 2);  // the config file is required
  EXPECT_THAT(lidarpr("config keys").output, HasSubstr("run.stages"));
}

TEST(RunCommand, RunsOnceThenSkipsAndRerunsWhatAChangeAffects) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto file = work.write("tiny.yaml", tiny_experiment(work.path(), backbone));
  const std::string run = fmt::format("run '{}'", file.string());
  const auto simulated = lidarpr(fmt::format("simulate '{}'", file.string()));
  ASSERT_EQ(simulated.exit_code, 0) << simulated.output;
  const fs::path runs = work / "runs" / "tiny";
  const std::size_t simulation_runs = count_runs(runs);  // simulate's own run folder

  // First run: every stage runs.
  auto result = lidarpr(run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* stage : {"cache", "train", "export", "eval"}) {
    EXPECT_THAT(stage_line(result.output, stage), HasSubstr(": running (")) << result.output;
  }
  EXPECT_THAT(result.output, HasSubstr("inter 00: R@1 "));
  const fs::path store = runs / "banks";
  for (const char* sequence : {"00", "01"})
    EXPECT_TRUE(fs::is_regular_file(store / sequence / "meta.json"));
  EXPECT_EQ(count_runs(runs), simulation_runs + 2);  // one training run, one evaluation

  // Second run: nothing to do.
  result = lidarpr(run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "cache"),
              HasSubstr("skipped (up to date: 2 cache files of 2 sequences verified)"));
  EXPECT_THAT(stage_line(result.output, "train"), HasSubstr("skipped (up to date: run "));
  EXPECT_THAT(stage_line(result.output, "export"), HasSubstr("skipped (up to date: 2 banks in "));
  EXPECT_THAT(stage_line(result.output, "eval"),
              HasSubstr("skipped (up to date: metrics of these banks"));
  EXPECT_THAT(result.output, HasSubstr("run finished: 0 stage(s) ran, 4 skipped as up to date"));
  EXPECT_EQ(count_runs(runs), simulation_runs + 2);

  // An eval setting reruns eval only; a dry run says so and does nothing.
  const std::string recall = " --set eval.recall_at=[1,2]";
  result = lidarpr(run + recall + " --dry-run");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "eval"),
              HasSubstr("would run (no evaluation of these banks"));
  EXPECT_EQ(count_runs(runs), simulation_runs + 2);
  result = lidarpr(run + recall);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* stage : {"cache", "train", "export"}) {
    EXPECT_THAT(stage_line(result.output, stage), HasSubstr("skipped (up to date"))
        << result.output;
  }
  EXPECT_THAT(stage_line(result.output, "eval"),
              HasSubstr("running (no evaluation of these banks"));
  EXPECT_EQ(count_runs(runs), simulation_runs + 3);

  // A training setting reruns training and, with the new checkpoint, export and eval (a
  // checkpoint that came out byte-identical would leave them up to date).
  const std::string head_lr = recall + " --set train.optimizer.head.lr=0.01";
  result =
      lidarpr(run + head_lr + " --only export");  // export needs a finished run of these inputs
  EXPECT_EQ(result.exit_code, 1) << result.output;
  EXPECT_THAT(result.output,
              HasSubstr("the train stage is not up to date (no finished run of tiny with these "
                        "training inputs) and --only leaves it out"));
  result = lidarpr(run + head_lr + " --dry-run");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "train"), HasSubstr("would run (no finished run of tiny"));
  EXPECT_THAT(stage_line(result.output, "export"),
              HasSubstr("pending (decided once train has run)"));
  result = lidarpr(run + head_lr);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "cache"), HasSubstr("skipped (up to date"));
  EXPECT_THAT(stage_line(result.output, "train"), HasSubstr("running (no finished run of tiny"));
  EXPECT_THAT(stage_line(result.output, "export"),
              HasSubstr("running (the bank of 01 was made from other inputs"));
  EXPECT_THAT(stage_line(result.output, "eval"), HasSubstr("running"));
  result = lidarpr(run + head_lr);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(result.output, HasSubstr("0 stage(s) ran, 4 skipped"));
  // The first training run still stands for the first config.
  result = lidarpr(run + recall + " --only train");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "train"), HasSubstr("skipped (up to date"));
  EXPECT_THAT(result.output, Not(HasSubstr("] eval: ")));

  // A damaged cache record is repaired; the training inputs did not change.
  fs::path cache_file;
  for (const auto& entry : fs::directory_iterator(work / "cache" / "kitti-00")) {
    if (entry.path().extension() == ".lpc") cache_file = entry.path();  // not the .build.lock
  }
  {
    std::fstream damage(cache_file, std::ios::in | std::ios::out | std::ios::binary);
    damage.seekp(
        static_cast<std::streamoff>(fs::file_size(cache_file) / 2));  // inside a record's payload
    damage.write("XXXXXXXX", 8);
  }
  result = lidarpr(run + head_lr + " --only cache train");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "cache"), HasSubstr("running (kitti/00 bev cache"));
  EXPECT_THAT(stage_line(result.output, "train"), HasSubstr("skipped (up to date"));

  // A bank that changed on disk is exported again; --force reruns what it is given.
  fs::remove(store / "00" / "descriptors.npy");
  result = lidarpr(run + head_lr + " --only export");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "export"), HasSubstr("running (the bank files in"));
  EXPECT_THAT(result.output, HasSubstr("00: 30 frames"));
  EXPECT_THAT(result.output, Not(HasSubstr("01: 30 frames")));  // 01 was up to date
  result = lidarpr(run + head_lr + " --only eval --force");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_THAT(stage_line(result.output, "eval"), HasSubstr("running (--force)"));
  EXPECT_THAT(result.output, Not(HasSubstr("] train: ")));
}

// SIGINT during `lidarpr train`: the run saves a checkpoint and exits 130 (a script can tell
// it from a finished run), its log.txt already holds the lines written before the signal,
// and `--resume` finishes it.
TEST(TrainCommand, InterruptSavesExitsWith130AndResumes) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto file = work.write("tiny.yaml", tiny_experiment(work.path(), backbone));
  ASSERT_EQ(lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  ASSERT_EQ(lidarpr(fmt::format("cache build '{}'", file.string())).exit_code, 0);
  const fs::path runs = work / "runs" / "tiny";
  const std::string script = fmt::format(
      R"('{0}' train '{1}' --set train.epochs=5 > '{2}/train.out' 2>&1 &
pid=$!
for i in $(seq 1 1200); do
  if grep -qs ': mined ' '{3}'/*/log.txt; then break; fi
  sleep 0.05
done
kill -INT $pid
wait $pid
echo "exit code $?")",
      testing::lidarpr_binary(), file.string(), work.path().string(), runs.string());
  const auto result = testing::run_command(script);
  const std::string output = testing::read_text(work / "train.out");
  EXPECT_THAT(result.output, HasSubstr("exit code 130")) << output;
  EXPECT_THAT(output, HasSubstr("interrupted: stopped after "));
  EXPECT_THAT(output, HasSubstr("continue with: lidarpr train --resume "));
  fs::path run_dir;
  for (const auto& entry : fs::directory_iterator(runs)) {
    if (fs::is_directory(entry.path() / "checkpoints")) run_dir = entry.path();
  }
  ASSERT_FALSE(run_dir.empty()) << output;
  EXPECT_TRUE(fs::is_symlink(run_dir / "checkpoints" / "last"));
  const std::string log_before = testing::read_text(run_dir / "log.txt");
  EXPECT_THAT(log_before, HasSubstr(": mined "));
  const auto resumed = lidarpr(fmt::format("train --resume '{}'", run_dir.string()));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  // The resumed run appends to the log: the part before the interrupt is kept.
  const std::string log_after = testing::read_text(run_dir / "log.txt");
  EXPECT_EQ(log_after.substr(0, log_before.size()), log_before);
  EXPECT_THAT(log_after.substr(log_before.size()), HasSubstr("resuming from "));
}

// A ROI that keeps no point: every projection is empty. The build and verify warn with the
// frame ids, and training refuses the frames rather than learning from blank images.
TEST(TrainCommand, EmptyProjectionsAreReportedAndRefused) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const auto file = work.write("tiny.yaml", tiny_experiment(work.path(), backbone));
  ASSERT_EQ(lidarpr(fmt::format("simulate '{}'", file.string())).exit_code, 0);
  const std::string above = "--set preprocess.roi.z_min=50 --set preprocess.roi.z_max=60";
  const auto built = lidarpr(fmt::format("cache build '{}' {}", file.string(), above));
  ASSERT_EQ(built.exit_code, 0) << built.output;
  EXPECT_THAT(built.output, HasSubstr("30 of 30 frames project to an empty image (frame ids "));
  const auto verified = lidarpr(fmt::format("cache verify '{}' {}", file.string(), above));
  EXPECT_EQ(verified.exit_code, 0) << verified.output;
  EXPECT_THAT(verified.output, HasSubstr("warning: 30 of 30 frames project to an empty image"));
  const auto trained = lidarpr(fmt::format("train '{}' {}", file.string(), above));
  EXPECT_EQ(trained.exit_code, 1) << trained.output;
  EXPECT_THAT(trained.output, HasSubstr("cannot train on sequence kitti/00 (bev cache "));
  EXPECT_THAT(trained.output, HasSubstr("30 of 30 frames project to an empty image"));
  EXPECT_THAT(trained.output, HasSubstr("or set train.data.blank_frames: skip"));
  // Left out instead, the frames are named in a warning; with every frame blank, nothing
  // is left to train on, and that is the error.
  const auto skipped = lidarpr(
      fmt::format("train '{}' {} --set train.data.blank_frames=skip", file.string(), above));
  EXPECT_EQ(skipped.exit_code, 1) << skipped.output;
  EXPECT_THAT(skipped.output, HasSubstr("left out of training (train.data.blank_frames: skip)"));
}

}  // namespace
}  // namespace lidarpr
