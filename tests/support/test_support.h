#pragma once
/// \file
/// Helpers shared by the test binaries.

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>

namespace lidarpr::testing {

/// A fresh folder under the system temp dir, removed (recursively) on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  /// Writes `content` to path()/name (creating folders) and returns the full path.
  std::filesystem::path write(const std::string& name, const std::string& content) const;

 private:
  std::filesystem::path path_;
};

/// The repository's source folder.
std::filesystem::path source_dir();

/// The whole content of a file ("" when it cannot be read).
std::string read_text(const std::filesystem::path& path);

/// `../shared` beside the checkout (real KITTI/NCLT samples), when present.
std::optional<std::filesystem::path> shared_dir();

/// True when LIDARPR_PYTHON runs and can import every module in `modules` (space separated).
bool python_has(const std::string& modules);

/// Result of running a command through the shell.
struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `command` with /bin/sh, capturing stdout+stderr.
CommandResult run_command(const std::string& command);

/// Path of the built `lidarpr` executable.
std::string lidarpr_binary();

/// Runs the built `lidarpr` with `arguments` (shell words, quoted by the caller).
CommandResult run_lidarpr(const std::string& arguments);

/// Path of the Python interpreter used for cross-checks.
std::string python_binary();

/// The torch device of the model, trainer and describe tests' fixtures: LIDARPR_TEST_DEVICE
/// when set (scripts/device_check.sh sets cuda:0 on a GPU machine), else "cpu".
std::string test_device();

}  // namespace lidarpr::testing

namespace lidarpr::testing {
/// True when CI=true (or 1) is set: then a test that would skip fails instead, so that a
/// green CI means every test ran (../shared, Python modules and the tiny backbone present).
bool skips_are_failures();
}  // namespace lidarpr::testing

/// Skips the current test (stream the reason into it, as into GTEST_SKIP), or fails it when
/// skips_are_failures(). Every skip in the tests goes through it.
#define LIDARPR_SKIP()                                                                           \
  return ::testing::internal::AssertHelper(                                                      \
             ::lidarpr::testing::skips_are_failures() ? ::testing::TestPartResult::kFatalFailure \
                                                      : ::testing::TestPartResult::kSkip,        \
             __FILE__, __LINE__,                                                                 \
             ::lidarpr::testing::skips_are_failures() ? "CI=true, so this test may not skip: "   \
                                                      : "") = ::testing::Message()

/// Skips the current test when ../shared is absent.
#define LIDARPR_REQUIRE_SHARED(var)                                                   \
  auto var##_optional = ::lidarpr::testing::shared_dir();                             \
  if (!var##_optional) LIDARPR_SKIP() << "../shared not present beside the checkout"; \
  const std::filesystem::path var = *var##_optional
