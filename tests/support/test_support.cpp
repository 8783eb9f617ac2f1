#include "support/test_support.h"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace lidarpr::testing {

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          fmt::format("lidarpr-test-{}-{}", ::getpid(), counter.fetch_add(1));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::filesystem::path TempDir::write(const std::string& name, const std::string& content) const {
  auto target = path_ / name;
  std::filesystem::create_directories(target.parent_path());
  std::ofstream out(target, std::ios::binary);
  out << content;
  return target;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::filesystem::path source_dir() {
  return LIDARPR_SOURCE_DIR;
}

bool skips_are_failures() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && (std::string(ci) == "true" || std::string(ci) == "1");
}

std::optional<std::filesystem::path> shared_dir() {
  if (const char* env = std::getenv("LIDARPR_SHARED_DIR")) {
    if (std::filesystem::is_directory(env)) return std::filesystem::path(env);
  }
  auto candidate = source_dir().parent_path() / "shared";
  if (std::filesystem::is_directory(candidate / "data")) return candidate;
  return std::nullopt;
}

CommandResult run_command(const std::string& command) {
  CommandResult result;
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> chunk{};
  std::size_t got;
  while ((got = std::fread(chunk.data(), 1, chunk.size(), pipe)) > 0) {
    result.output.append(chunk.data(), got);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string python_binary() {
  return LIDARPR_PYTHON;
}

std::string test_device() {
  const char* device = std::getenv("LIDARPR_TEST_DEVICE");
  return device != nullptr && *device != '\0' ? device : "cpu";
}

bool python_has(const std::string& modules) {
  std::string imports;
  for (std::size_t start = 0; start < modules.size();) {
    std::size_t end = modules.find(' ', start);
    if (end == std::string::npos) end = modules.size();
    if (end > start) imports += "import " + modules.substr(start, end - start) + "; ";
    start = end + 1;
  }
  return run_command(fmt::format("'{}' -c '{}'", python_binary(), imports)).exit_code == 0;
}

std::string lidarpr_binary() {
  return LIDARPR_BINARY;
}

CommandResult run_lidarpr(const std::string& arguments) {
  return run_command(fmt::format("'{}' {}", lidarpr_binary(), arguments));
}

}  // namespace lidarpr::testing
