#pragma once
/// \file
/// `--nproc-per-node N` on one machine: starts N copies of this executable as the ranks
/// of one world (RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR=127.0.0.1 and a free
/// MASTER_PORT in their environment, as torchrun sets them), forwards Ctrl-C to them once,
/// and waits. The workers die with it: when the launcher is gone (kill -9 included), each
/// gets SIGINT from the kernel (PR_SET_PDEATHSIG) and stops as on Ctrl-C, after saving.
/// Torch-free.

#include <string>
#include <vector>

namespace lidarpr::distributed {

struct WorkerExit {
  int rank = 0;
  int exit_code = 0;  ///< The worker's exit status; 128 + n when killed by signal n
  bool signaled = false;
  /// Killed by the launcher itself (after another rank failed and grace_s passed), not by
  /// whatever ended the rank that failed first.
  bool stopped_by_launcher = false;
};

struct LaunchResult {
  std::vector<WorkerExit> workers;
  /// 0 when every worker succeeded; 130 when they stopped on Ctrl-C; else the exit code of
  /// the lowest rank that failed on its own (not one the launcher stopped).
  int exit_code = 0;
  std::string summary;  ///< "rank 1 was killed by signal 9; rank 0 exited with 1"
};

/// Runs `arguments` (argv[1..] of this executable, without --nproc-per-node) in `workers`
/// processes. Each gets OMP_NUM_THREADS = cores / workers unless the environment sets it.
/// After the first worker fails, the others get `grace_s` to stop on their own (their
/// collectives time out), then are killed.
LaunchResult launch_local_workers(int workers, const std::vector<std::string>& arguments,
                                  double grace_s);

/// This process's command line without its executable (from /proc/self/cmdline).
std::vector<std::string> own_arguments();

/// `arguments` without `--name value` and `--name=value`.
std::vector<std::string> without_option(const std::vector<std::string>& arguments,
                                        const std::string& name);

}  // namespace lidarpr::distributed
