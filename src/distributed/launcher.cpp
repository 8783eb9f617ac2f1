#include "distributed/launcher.h"

#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <thread>

#include "core/error.h"
#include "distributed/world.h"

namespace lidarpr::distributed {
namespace {

std::atomic<int> forwarded_signal{0};

extern "C" void remember_signal(int signal_number) {
  forwarded_signal.store(signal_number);
}

/// The exit code of a waitpid status: the status, or 128 + the signal.
WorkerExit decode(int rank, int status) {
  WorkerExit exit;
  exit.rank = rank;
  if (WIFSIGNALED(status)) {
    exit.signaled = true;
    exit.exit_code = 128 + WTERMSIG(status);
  } else {
    exit.exit_code = WEXITSTATUS(status);
  }
  return exit;
}

std::string describe(const WorkerExit& exit) {
  if (exit.stopped_by_launcher) {
    return fmt::format("rank {} was stopped by the launcher after another rank failed", exit.rank);
  }
  return exit.signaled
             ? fmt::format("rank {} was killed by signal {}", exit.rank, exit.exit_code - 128)
             : fmt::format("rank {} exited with {}", exit.rank, exit.exit_code);
}

}  // namespace

std::vector<std::string> own_arguments() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> arguments;
  std::string current;
  for (char c : text) {
    if (c == '\0') {
      arguments.push_back(current);
      current.clear();
    } else {
      current += c;
    }
  }
  if (!arguments.empty()) arguments.erase(arguments.begin());  // the executable
  return arguments;
}

std::vector<std::string> without_option(const std::vector<std::string>& arguments,
                                        const std::string& name) {
  std::vector<std::string> kept;
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    if (arguments[i] == name) {
      ++i;  // and its value
      continue;
    }
    if (arguments[i].rfind(name + "=", 0) == 0) continue;
    kept.push_back(arguments[i]);
  }
  return kept;
}

LaunchResult launch_local_workers(int workers, const std::vector<std::string>& arguments,
                                  double grace_s) {
  const int port = free_local_port();
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string threads = std::to_string(std::max(1u, cores / static_cast<unsigned>(workers)));
  std::vector<pid_t> pids;
  const pid_t launcher = ::getpid();
  for (int rank = 0; rank < workers; ++rank) {
    const pid_t pid = ::fork();
    if (pid < 0) fail("cannot start worker {} of {}: fork failed", rank, workers);
    if (pid == 0) {
      // Own process group: the terminal's Ctrl-C reaches the launcher, which forwards it
      // once (a second SIGINT would make a worker quit without saving).
      ::setpgid(0, 0);
      // A worker dies with its launcher: if the launcher goes (kill -9, a crash), the
      // kernel sends the worker SIGINT, which stops it as Ctrl-C does (training finishes its
      // step and saves). The death signal survives execv; a launcher that died before
      // prctl ran is caught by the parent check.
      ::prctl(PR_SET_PDEATHSIG, SIGINT);
      if (::getppid() != launcher) ::_exit(130);
      ::setenv("RANK", std::to_string(rank).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
      ::setenv("WORLD_SIZE", std::to_string(workers).c_str(), 1);
      ::setenv("LOCAL_WORLD_SIZE", std::to_string(workers).c_str(), 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      ::setenv("OMP_NUM_THREADS", threads.c_str(), 0);
      std::vector<char*> argv;
      std::string self = "/proc/self/exe";
      argv.push_back(self.data());
      std::vector<std::string> copies = arguments;
      for (auto& a : copies) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv("/proc/self/exe", argv.data());
      ::_exit(127);
    }
    pids.push_back(pid);
  }
  struct sigaction action {};
  action.sa_handler = remember_signal;
  sigemptyset(&action.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  ::sigaction(SIGINT, &action, &old_int);
  ::sigaction(SIGTERM, &action, &old_term);

  LaunchResult result;
  result.workers.resize(pids.size());
  std::vector<bool> done(pids.size(), false);
  std::vector<bool> killed_here(pids.size(), false);  ///< SIGKILLed by the launcher's grace rule
  std::size_t remaining = pids.size();
  bool failed = false;
  auto kill_deadline = std::chrono::steady_clock::time_point::max();
  while (remaining > 0) {
    if (const int signal_number = forwarded_signal.exchange(0); signal_number != 0) {
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (!done[r]) ::kill(pids[r], signal_number);
      }
    }
    if (std::chrono::steady_clock::now() > kill_deadline) {
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (!done[r]) {
          ::kill(pids[r], SIGKILL);
          killed_here[r] = true;
        }
      }
      kill_deadline = std::chrono::steady_clock::time_point::max();
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    for (std::size_t r = 0; r < pids.size(); ++r) {
      if (pids[r] != pid || done[r]) continue;
      done[r] = true;
      --remaining;
      result.workers[r] = decode(static_cast<int>(r), status);
      result.workers[r].stopped_by_launcher = killed_here[r] && result.workers[r].signaled &&
                                              result.workers[r].exit_code == 128 + SIGKILL;
      const int code = result.workers[r].exit_code;
      if (code != 0 && code != 130 && !failed) {
        failed = true;
        kill_deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(grace_s * 1000));
      }
    }
  }
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);

  bool all_ok = true, all_stopped = true;
  for (const auto& w : result.workers) {
    all_ok = all_ok && w.exit_code == 0;
    all_stopped = all_stopped && (w.exit_code == 0 || w.exit_code == 130);
  }
  if (all_ok) return result;
  for (const auto& w : result.workers) {
    if (w.exit_code == 0) continue;
    result.summary += (result.summary.empty() ? "" : "; ") + describe(w);
    // The failure that caused the stop, not the launcher's own SIGKILL of the others.
    if (result.exit_code == 0 && w.exit_code != 130 && !w.stopped_by_launcher) {
      result.exit_code = w.exit_code;
    }
  }
  for (const auto& w : result.workers) {
    if (result.exit_code == 0 && w.exit_code != 0 && w.exit_code != 130)
      result.exit_code = w.exit_code;
  }
  if (all_stopped) result.exit_code = 130;
  return result;
}

}  // namespace lidarpr::distributed
