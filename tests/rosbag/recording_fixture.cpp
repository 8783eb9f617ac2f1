#include "rosbag/recording_fixture.h"

#include <fmt/format.h>

#include <map>
#include <mutex>
#include <stdexcept>

#include "support/test_support.h"

namespace lidarpr::testing {

namespace {

/// The Python modules each writer imports.
std::string writer_modules(const std::string& writer) {
  if (writer == "write_ros1_bag.py") {
    return "numpy rosbag roslz4 sensor_msgs.msg nav_msgs.msg tf2_msgs.msg geometry_msgs.msg";
  }
  if (writer == "write_mcap.py") return "numpy lz4.frame zstandard";
  return "numpy sqlite3";
}

}  // namespace

std::optional<std::string> why_not_writable(const std::string& writer) {
  if (!shared_dir()) return "../shared (the real KITTI scans the recordings carry) is not present";
  if (!python_has(writer_modules(writer))) {
    return fmt::format("{} cannot import {} (scripts/install_deps.sh installs them)",
                       python_binary(), writer_modules(writer));
  }
  return std::nullopt;
}

std::optional<std::filesystem::path> written_recording(const std::string& writer,
                                                       const std::string& arguments,
                                                       const std::string& file_name,
                                                       std::string& why) {
  static std::mutex mutex;
  static std::map<std::string, std::filesystem::path> written;
  static TempDir folder;  // lives until the test binary exits
  const std::lock_guard lock(mutex);
  const std::string key = writer + " " + arguments + " " + file_name;
  if (const auto found = written.find(key); found != written.end()) return found->second;

  if (const auto reason = why_not_writable(writer)) {
    why = *reason;
    return std::nullopt;
  }
  const auto out = folder / file_name;
  const auto result =
      run_command(fmt::format("'{}' '{}' --shared '{}' --out '{}' {}", python_binary(),
                              (source_dir() / "tests" / "rosbag" / writer).string(),
                              shared_dir()->string(), out.string(), arguments));
  if (result.exit_code != 0) {
    throw std::runtime_error(fmt::format("{} {} failed (exit {}):\n{}", writer, arguments,
                                         result.exit_code, result.output));
  }
  written.emplace(key, out);
  return out;
}

}  // namespace lidarpr::testing
