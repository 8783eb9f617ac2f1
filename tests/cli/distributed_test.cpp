// Data-parallel training on c10d's Gloo backend, 2 CPU processes on 127.0.0.1: the same
// weights, losses and mined tuples as one process, workers started by `--nproc-per-node`
// or by torchrun's environment variables, and the faults (a killed worker, Ctrl-C on one).

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/tiny_experiment.h"
#include "distributed/world.h"
#include "model/model_fixture.h"
#include "support/test_support.h"

namespace lidarpr {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

testing::CommandResult lidarpr(const std::string& arguments) {
  return testing::run_lidarpr(arguments);
}

/// The tiny world simulated and cached, with `epochs` epochs and mining every epoch. The
/// 60 s timeout leaves room for a worker that starts late on a loaded CI machine; a dead
/// peer is noticed at once (its connection closes), not after the timeout.
fs::path prepare(const TempDir& work, const fs::path& backbone, int epochs) {
  const auto file = work.write("tiny.yaml", testing::tiny_experiment(work.path(), backbone));
  const std::string sets = fmt::format(
      "--set train.epochs={} --set train.mining.every=1 --set train.distributed.timeout_s=60",
      epochs);
  const auto config = work.write("ddp.yaml", fmt::format("base: {}\n", file.string()));
  EXPECT_EQ(lidarpr(fmt::format("simulate '{}'", config.string())).exit_code, 0);
  EXPECT_EQ(lidarpr(fmt::format("cache build '{}'", config.string())).exit_code, 0);
  return work.write("ddp_args.txt", fmt::format("'{}' {}", config.string(), sets));
}

std::string arguments_of(const fs::path& file) {
  return testing::read_text(file);
}

/// The only run folder of `experiment` under work/runs.
fs::path run_of(const TempDir& work, const std::string& experiment) {
  fs::path found;
  for (const auto& entry : fs::directory_iterator(work / "runs" / experiment)) found = entry.path();
  return found;
}

std::vector<double> losses(const fs::path& run) {
  std::istringstream in(testing::read_text(run / "steps.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string cell;
    for (int column = 0; column < 4; ++column) std::getline(cells, cell, ',');
    out.push_back(std::stod(cell));
  }
  return out;
}

TEST(DistributedTrain, TwoWorkersGiveTheWeightsOfOneProcess) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 2));
  const auto one = lidarpr(fmt::format("train {} --set experiment=one", args));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto two = lidarpr(fmt::format("train {} --set experiment=two --nproc-per-node 2", args));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_THAT(two.output, HasSubstr("data-parallel training: rank 0 of 2 (gloo"));
  // Rank 0 alone writes: one run folder, one summary line.
  const fs::path a = run_of(work, "one"), b = run_of(work, "two");
  const auto la = losses(a), lb = losses(b);
  ASSERT_EQ(la.size(), lb.size());
  ASSERT_GE(la.size(), 6u);
  for (std::size_t i = 0; i < la.size(); ++i) EXPECT_NEAR(la[i], lb[i], 1e-5) << "step " << i + 1;
  // The same mined tuples (mining ran at both epochs, on banks described in two shares).
  EXPECT_EQ(testing::read_text(a / "checkpoints" / "last" / "mining.npy"),
            testing::read_text(b / "checkpoints" / "last" / "mining.npy"));
  if (!testing::python_has("torch")) LIDARPR_SKIP() << "no Python torch to compare the weights";
  const auto script = work.write("compare.py", R"PY(
import sys, torch
def tensors(path):  # model.pt is a TorchScript archive of named tensors
    module = torch.jit.load(path)
    return dict(module.named_parameters()) or module.state_dict()
a, b = tensors(sys.argv[1]), tensors(sys.argv[2])
assert a.keys() == b.keys() and len(a) > 0
print(max((a[k] - b[k]).abs().max().item() for k in a if a[k].is_floating_point()))
)PY");
  const auto compared =
      testing::run_command(fmt::format("{} {} {} {}", testing::python_binary(), script.string(),
                                       (a / "checkpoints" / "last" / "model.pt").string(),
                                       (b / "checkpoints" / "last" / "model.pt").string()));
  ASSERT_EQ(compared.exit_code, 0) << compared.output;
  // Not 1e-5: the two halves of a step sum their gradients in another order than one
  // batch does, and AdamW divides a near-zero gradient by its own RMS, so a rounding-level
  // difference of such a gradient moves its weight by up to a fraction of the learning
  // rate (1e-3 for the head). A gradient that was not summed would move it by the learning
  // rate at every step, and the losses above would part.
  EXPECT_LT(std::stod(compared.output), 5e-4) << compared.output;
}

/// Two workers started in `work` as torchrun starts them; once rank 0 has written its
/// first checkpoint, rank 1 gets `signal` (KILL, INT). The output is "exit <rank 0's
/// status> <rank 1's>", then both logs.
testing::CommandResult torchrun_pair(const TempDir& work, const std::string& args,
                                     const std::string& experiment, const std::string& signal) {
  const std::string env =
      fmt::format("WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT={} OMP_NUM_THREADS=1",
                  distributed::free_local_port());
  return testing::run_command(fmt::format(
      "cd '{0}'; "
      "env {1} RANK=0 '{2}' train {3} --set experiment={4} > rank0.log 2>&1 & r0=$!; "
      "env {1} RANK=1 '{2}' train {3} --set experiment={4} > rank1.log 2>&1 & r1=$!; "
      "for i in $(seq 300); do ls runs/{4}/*/checkpoints/last > /dev/null 2>&1 && break; "
      "sleep 0.1; done; kill -{5} $r1; "
      "wait $r0; e0=$?; wait $r1; e1=$?; echo \"exit $e0 $e1\"; cat rank0.log rank1.log",
      work.path().string(), env, testing::lidarpr_binary(), args, experiment, signal));
}

/// Runs `command` in `work` and sends it Ctrl-C once an epoch has finished after the
/// resume (every rank is then in the step loop, its interrupt handler installed), however
/// slowly a loaded machine starts it. The output is its log, then "exit <status>".
testing::CommandResult interrupt_after_an_epoch(const TempDir& work, const std::string& command) {
  return testing::run_command(fmt::format(
      "cd '{}'; {} > interrupted.log 2>&1 & p=$!; "
      "for i in $(seq 1200); do grep -Eq 'epoch [0-9]+/[0-9]+:' interrupted.log && break; "
      "sleep 0.1; done; kill -INT $p; wait $p; e=$?; cat interrupted.log; echo \"exit $e\"",
      work.path().string(), command));
}

TEST(DistributedTrain, AKilledWorkerStopsTheOtherWithItsRankNamedAndResumeContinues) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 200));
  const auto result = torchrun_pair(work, args, "killed", "KILL");
  EXPECT_THAT(result.output, HasSubstr("exit 1 137"));
  EXPECT_THAT(result.output, HasSubstr("rank 0 of 2: "));
  EXPECT_THAT(result.output, HasSubstr("another worker died, hung or was interrupted"));
  const fs::path run = run_of(work, "killed");
  ASSERT_TRUE(fs::exists(run / "checkpoints" / "last")) << result.output;
  // One process continues the run from its last checkpoint (another world size); Ctrl-C
  // after an epoch stops it with a checkpoint.
  const auto resumed = interrupt_after_an_epoch(
      work, fmt::format("'{}' train --resume '{}'", testing::lidarpr_binary(), run.string()));
  EXPECT_THAT(resumed.output, HasSubstr("exit 130")) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("resuming from "));
}

TEST(DistributedTrain, CtrlCOnOneWorkerSavesOnceAndBothExit130) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 200));
  const auto result = torchrun_pair(work, args, "stopped", "INT");
  EXPECT_THAT(result.output, HasSubstr("exit 130 130")) << result.output;
  EXPECT_THAT(result.output, HasSubstr("continue with `lidarpr train --resume"));
  // Rank 0 alone saved and said so.
  std::size_t saved = 0;
  for (std::size_t at = result.output.find("interrupted a"); at != std::string::npos;
       at = result.output.find("interrupted a", at + 1)) {
    ++saved;
  }
  EXPECT_EQ(saved, 1u) << result.output;
  const fs::path run = run_of(work, "stopped");
  // The interrupted step's checkpoint, written once by rank 0, resumed by two workers that
  // the launcher starts; Ctrl-C to the launcher reaches both once, and both save and stop.
  const auto resumed =
      interrupt_after_an_epoch(work, fmt::format("'{}' train --resume '{}' --nproc-per-node 2",
                                                 testing::lidarpr_binary(), run.string()));
  EXPECT_THAT(resumed.output, HasSubstr("resuming from ")) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("exit 130")) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("the workers stopped after saving"));
}

/// Pids of the running processes started as /proc/self/exe (the launcher's workers) whose
/// command line holds `needle`.
std::vector<int> workers_with(const std::string& needle) {
  std::vector<int> pids;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string cmdline = testing::read_text(entry.path() / "cmdline");
    if (cmdline.rfind(std::string("/proc/self/exe") + '\0', 0) != 0) continue;
    if (cmdline.find(needle) == std::string::npos) continue;
    // A zombie (exited, not yet reaped by its new parent) is gone for this purpose.
    if (testing::read_text(entry.path() / "stat").find(") Z ") != std::string::npos) continue;
    pids.push_back(std::stoi(name));
  }
  return pids;
}

TEST(DistributedTrain, KillingTheLauncherStopsItsWorkersAfterTheySave) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 200));
  // kill -9 of the launcher once an epoch has passed: nothing can forward a signal then.
  const auto killed = testing::run_command(fmt::format(
      "cd '{0}'; '{1}' train {2} --set experiment=orphans --nproc-per-node 2 > launcher.log 2>&1 "
      "& p=$!; for i in $(seq 1200); do grep -Eq 'epoch [0-9]+/[0-9]+:' launcher.log && break; "
      "sleep 0.1; done; kill -KILL $p; wait $p; echo \"launcher $?\"",
      work.path().string(), testing::lidarpr_binary(), args));
  EXPECT_THAT(killed.output, HasSubstr("launcher 137"));
  // The workers notice (PR_SET_PDEATHSIG), finish their step, save once and exit.
  for (int i = 0; i < 600 && !workers_with(work.path().string()).empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const auto left = workers_with(work.path().string());
  for (const int pid : left) ::kill(pid, SIGKILL);
  EXPECT_TRUE(left.empty()) << left.size() << " workers outlived their launcher by 60 s";
  const std::string log = testing::read_text(work / "launcher.log");
  EXPECT_THAT(log, HasSubstr("continue with `lidarpr train --resume")) << log;
  EXPECT_TRUE(fs::exists(run_of(work, "orphans") / "checkpoints" / "last")) << log;
}

TEST(DistributedExport, TwoWorkersWriteTheBytesOfOneProcess) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 1));
  // Batches of 4 over 30 frames: 8 batches, the last one short, 4 for each rank.
  const std::string sets = "--set eval.batch_size=4 --sequence 00 01";
  // One thread, as each worker has: a GEMM's rounding may depend on the thread count.
  const auto one = testing::run_command(
      fmt::format("OMP_NUM_THREADS=1 '{}' export {} {} --out '{}'", testing::lidarpr_binary(), args,
                  sets, (work / "one").string()));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto two = lidarpr(fmt::format("export {} {} --out '{}' --nproc-per-node 2", args, sets,
                                       (work / "two").string()));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_THAT(two.output, HasSubstr("data-parallel export: rank 0 of 2 (gloo"));
  std::size_t files = 0;
  for (const char* sequence : {"00", "01"}) {
    for (const auto& entry : fs::directory_iterator(work / "one" / sequence)) {
      const fs::path other = work / "two" / sequence / entry.path().filename();
      EXPECT_TRUE(testing::read_text(entry.path()) == testing::read_text(other))
          << other << " differs from " << entry.path();
      ++files;
    }
  }
  EXPECT_GE(files, 12u);  // descriptors, poses, timestamps, frame ids, meta, index (x2)
  // Scan Context does not share its description: a clear error, not a partial bank.
  const auto scan_context = lidarpr(fmt::format(
      "export {} --set describer=scan_context --sequence 00 --out '{}' --nproc-per-node 2", args,
      (work / "sc").string()));
  EXPECT_EQ(scan_context.exit_code, 1) << scan_context.output;
  EXPECT_THAT(scan_context.output, HasSubstr("built for the place model only"));
  EXPECT_FALSE(fs::exists(work / "sc" / "meta.json"));
}

TEST(DistributedEval, TwoWorkersEvaluateAsOneProcess) {
  LIDARPR_REQUIRE_TINY_BACKBONE(backbone, 1);
  TempDir work;
  const std::string args = arguments_of(prepare(work, backbone, 1));
  // Queries 01 against database 00, batches of 4: the two ranks share every bank.
  const std::string sets = "--set eval.batch_size=4 --sequence 00 01 --database-sequence 00";
  const auto one = testing::run_command(
      fmt::format("OMP_NUM_THREADS=1 '{}' eval {} {} --set experiment=one --banks '{}'",
                  testing::lidarpr_binary(), args, sets, (work / "banks_one").string()));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto two =
      lidarpr(fmt::format("eval {} {} --set experiment=two --banks '{}' "
                          "--nproc-per-node 2",
                          args, sets, (work / "banks_two").string()));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_THAT(two.output, HasSubstr("data-parallel evaluation: rank 0 of 2 (gloo"));
  const auto summary = [](const std::string& output) {
    std::vector<std::string> lines;
    std::istringstream in(output);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("inter ", 0) == 0) lines.push_back(line);
    }
    return lines;
  };
  ASSERT_EQ(summary(one.output).size(), 1u) << one.output;
  EXPECT_EQ(summary(two.output), summary(one.output));  // rank 0 alone reports
  // The same matches, and the same bank bytes in the store (written by rank 0 alone).
  EXPECT_EQ(testing::read_text(run_of(work, "two") / "matches.csv"),
            testing::read_text(run_of(work, "one") / "matches.csv"));
  for (const char* sequence : {"00", "01"}) {
    EXPECT_EQ(testing::read_text(work / "banks_two" / sequence / "descriptors.npy"),
              testing::read_text(work / "banks_one" / sequence / "descriptors.npy"))
        << sequence;
  }
  // A stored bank is evaluated in one process: the option is refused there.
  const auto stored = lidarpr(fmt::format("eval {} --bank '{}' --nproc-per-node 2", args,
                                          (work / "banks_one" / "01").string()));
  EXPECT_EQ(stored.exit_code, 1) << stored.output;
  EXPECT_THAT(stored.output, HasSubstr("--nproc-per-node is for evaluating the model"));
}

TEST(DistributedTrain, BadEnvironmentAndTakenPortAreUserErrors) {
  const auto partial = testing::run_command(fmt::format(
      "env WORLD_SIZE=2 RANK=0 '{}' train --set output.root=/tmp/none", testing::lidarpr_binary()));
  EXPECT_EQ(partial.exit_code, 1) << partial.output;
  EXPECT_THAT(partial.output, HasSubstr("WORLD_SIZE=2 but MASTER_ADDR is not set"));
  const auto rank = testing::run_command(
      fmt::format("env WORLD_SIZE=2 RANK=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=1 '{}' train x.yaml",
                  testing::lidarpr_binary()));
  EXPECT_EQ(rank.exit_code, 1) << rank.output;
  EXPECT_THAT(rank.output,
              HasSubstr("environment variable RANK='2': expected a whole number in [0, 1]"));

  // A second rank 0 on a port that the first one serves; the first waits 3 s for a peer.
  TempDir work;
  const auto config = work.write("short.yaml", "train: {distributed: {timeout_s: 3}}\n");
  const std::string env =
      fmt::format("env WORLD_SIZE=2 RANK=0 MASTER_ADDR=127.0.0.1 MASTER_PORT={}",
                  distributed::free_local_port());
  const auto taken = testing::run_command(
      fmt::format("{0} '{1}' train '{2}' > first.log 2>&1 & sleep 1; {0} '{1}' train '{2}' 2>&1; "
                  "echo \"second $?\"; "
                  "wait $!; echo \"first $?\"; cat first.log",
                  env, testing::lidarpr_binary(), config.string()));
  EXPECT_THAT(taken.output, HasSubstr("second 1"));
  EXPECT_THAT(taken.output, HasSubstr("MASTER_PORT is already in use: choose another"));
  EXPECT_THAT(taken.output, HasSubstr("first 1"));
  EXPECT_THAT(taken.output, HasSubstr("cannot serve the rendezvous at 127.0.0.1:"));
  // The first names the peer that never came, after its timeout.
  EXPECT_THAT(taken.output, HasSubstr("1 of 2 workers reached the rendezvous at 127.0.0.1:"));
  EXPECT_THAT(taken.output, HasSubstr("within train.distributed.timeout_s = 3 s"));
}

}  // namespace
}  // namespace lidarpr
