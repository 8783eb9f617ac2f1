// lidarpr_fuzz: a deterministic mutation fuzzer for every reader of untrusted files.
//
//   lidarpr_fuzz [--target NAME ...] [--seconds S] [--iterations N] [--seed N]
//                [--corpus DIR] [--findings DIR] [--replay-only] [--list]
//
// For each target it first replays the committed regression corpus (corpus/<target>/*) and
// the target's valid seeds, then runs mutants of them for S seconds (or N executions). A
// lidarpr::Error is the expected answer to a bad input. A finding is anything else: another
// exception (an internal error, std::bad_alloc), a single allocation above 256 MiB (a
// runaway allocation: the inputs are at most 1 MiB), an execution longer than 20 s, or a
// crash; its input is written to the findings folder. Exit status 1 when there is one.
#include <fcntl.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <typeinfo>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "fuzz/fuzz_targets.h"
#include "fuzz/mutator.h"

namespace fs = std::filesystem;

// --- Runaway allocations --------------------------------------------------------------
// Replacing the global operator new is how a test binary sees every allocation the readers
// make (std::vector, std::string, yaml-cpp nodes). Under AddressSanitizer, whose allocator
// has its own limit, the replacement is left out.
#if !defined(__SANITIZE_ADDRESS__)
namespace {
constexpr std::size_t kMaxAllocation = std::size_t{256} << 20;
std::atomic<std::size_t> g_runaway_bytes{0};
}  // namespace

void* operator new(std::size_t size) {
  if (size > kMaxAllocation) {
    g_runaway_bytes.store(size);
    throw std::bad_alloc();
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
#else
namespace {
std::atomic<std::size_t> g_runaway_bytes{0};
}  // namespace
#endif

namespace {

// --- Crashes and hangs: the input in flight is written out by the signal handler --------
constexpr unsigned kHangSeconds = 20;
const std::string* g_current_input = nullptr;
int g_crash_fd = -1;

extern "C" void on_fatal_signal(int signal) {
  if (g_crash_fd >= 0 && g_current_input != nullptr) {
    const auto ignored = ::write(g_crash_fd, g_current_input->data(), g_current_input->size());
    (void)ignored;
    ::fsync(g_crash_fd);
  }
  const char message[] =
      "\nlidarpr_fuzz: fatal signal (crash or hang); the input is in the findings folder\n";
  const auto ignored = ::write(STDERR_FILENO, message, sizeof(message) - 1);
  (void)ignored;
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

void install_handlers() {
  for (const int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM}) {
    std::signal(s, on_fatal_signal);
  }
}

struct Options {
  std::vector<std::string> targets;
  double seconds = 2.0;
  std::size_t iterations = 0;  // 0 = no limit
  std::uint64_t seed = 1;
  fs::path corpus = fs::path(LIDARPR_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  fs::path findings = "fuzz-findings";
  bool replay_only = false;
  bool list = false;
};

Options parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "lidarpr_fuzz: {} needs a value\n", arg);
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--target") {
      options.targets.push_back(value());
    } else if (arg == "--seconds") {
      options.seconds = std::stod(value());
    } else if (arg == "--iterations") {
      options.iterations = std::stoull(value());
    } else if (arg == "--seed") {
      options.seed = std::stoull(value());
    } else if (arg == "--corpus") {
      options.corpus = value();
    } else if (arg == "--findings") {
      options.findings = value();
    } else if (arg == "--replay-only") {
      options.replay_only = true;
    } else if (arg == "--list") {
      options.list = true;
    } else {
      fmt::print(stderr, "lidarpr_fuzz: unknown argument '{}' (see the comment in fuzz_main.cpp)\n",
                 arg);
      std::exit(2);
    }
  }
  return options;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Tally {
  std::size_t executions = 0, rejected = 0, accepted = 0, findings = 0, corpus = 0;
  double seconds = 0;
};

class Runner {
 public:
  Runner(const lidarpr::fuzz::FuzzTarget& target, const Options& options, fs::path scratch)
      : target_(target), options_(options), scratch_(std::move(scratch)) {
    fs::create_directories(options_.findings);
    crash_path_ = options_.findings / (target_.name + "-crash.bin");
    g_crash_fd = ::open(crash_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  ~Runner() {
    ::close(g_crash_fd);
    g_crash_fd = -1;
    fs::remove(crash_path_);  // no crash: nothing to keep
  }

  void execute(const std::string& input) {
    g_current_input = &input;
    g_runaway_bytes.store(0);
    ::alarm(kHangSeconds);
    std::string finding;
    try {
      target_.run(input, scratch_);
      ++tally_.accepted;
    } catch (const lidarpr::Error&) {
      ++tally_.rejected;
    } catch (const std::exception& error) {
      finding = fmt::format("{}: {}", typeid(error).name(), error.what());
    }
    ::alarm(0);
    if (const std::size_t bytes = g_runaway_bytes.load(); bytes > 0) {
      finding = fmt::format("runaway allocation of {} bytes ({})", bytes, finding);
    }
    ++tally_.executions;
    g_current_input = nullptr;
    if (!finding.empty()) record(input, finding);
  }

  Tally& tally() { return tally_; }

 private:
  void record(const std::string& input, const std::string& finding) {
    const fs::path path =
        options_.findings / fmt::format("{}-{:03d}.bin", target_.name, tally_.findings);
    std::ofstream(path, std::ios::binary)
        .write(input.data(), static_cast<std::streamsize>(input.size()));
    ++tally_.findings;
    fmt::print(stderr, "FINDING {} #{}: {} (input: {}, {} bytes)\n", target_.name, tally_.findings,
               finding.substr(0, 300), path.string(), input.size());
  }

  const lidarpr::fuzz::FuzzTarget& target_;
  const Options& options_;
  fs::path scratch_;
  fs::path crash_path_;
  Tally tally_;
};

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  spdlog::set_level(spdlog::level::off);  // readers' warnings would flood the output
  install_handlers();
  char scratch_template[] = "/tmp/lidarpr-fuzz-XXXXXX";
  if (::mkdtemp(scratch_template) == nullptr) {
    fmt::print(stderr, "lidarpr_fuzz: cannot create a scratch folder\n");
    return 2;
  }
  const fs::path scratch = scratch_template;
  const auto targets = lidarpr::fuzz::fuzz_targets(scratch / "seeds");
  if (options.list) {
    for (const auto& target : targets) fmt::print("{}\n", target.name);
    fs::remove_all(scratch);
    return 0;
  }
  for (const auto& name : options.targets) {
    bool known = false;
    for (const auto& target : targets) known = known || target.name == name;
    if (!known) {
      fmt::print(stderr, "lidarpr_fuzz: no target '{}' (--list shows them)\n", name);
      return 2;
    }
  }

  fmt::print("{:<22} {:>7} {:>10} {:>9} {:>9} {:>8} {:>9}\n", "target", "corpus", "executions",
             "rejected", "accepted", "findings", "exec/s");
  std::fflush(stdout);
  std::size_t findings = 0, executions = 0;
  for (const auto& target : targets) {
    if (!options.targets.empty() && std::find(options.targets.begin(), options.targets.end(),
                                              target.name) == options.targets.end()) {
      continue;
    }
    const fs::path work = scratch / target.name;
    fs::create_directories(work);
    Runner runner(target, options, work);
    std::vector<std::string> pool = target.seeds;
    const fs::path corpus = options.corpus / target.name;
    if (fs::is_directory(corpus)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(corpus)) files.push_back(entry.path());
      std::sort(files.begin(), files.end());
      for (const auto& file : files) pool.push_back(read_bytes(file));
      runner.tally().corpus = files.size();
    }
    const auto start = std::chrono::steady_clock::now();
    for (const auto& input : pool) runner.execute(input);
    if (!options.replay_only) {
      lidarpr::Rng rng = lidarpr::Rng(options.seed).derive(target.name);
      const auto deadline = start + std::chrono::duration<double>(options.seconds);
      while ((options.iterations == 0 || runner.tally().executions < options.iterations) &&
             std::chrono::steady_clock::now() < deadline) {
        const std::string& parent = pool[rng.uniform_index(pool.size())];
        runner.execute(lidarpr::fuzz::mutate(parent, pool, target.text, rng));
      }
    }
    Tally& t = runner.tally();
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print("{:<22} {:>7} {:>10} {:>9} {:>9} {:>8} {:>9.0f}\n", target.name, t.corpus,
               t.executions, t.rejected, t.accepted, t.findings,
               t.seconds > 0 ? static_cast<double>(t.executions) / t.seconds : 0.0);
    std::fflush(stdout);
    findings += t.findings;
    executions += t.executions;
  }
  fs::remove_all(scratch);
  fmt::print("{} executions, {} findings\n", executions, findings);
  return findings == 0 ? 0 : 1;
}
