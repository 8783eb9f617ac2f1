#pragma once
/// \file
/// Recordings that lidarpr did not write, for the rosbag tests: the Python writers beside
/// this file (write_ros1_bag.py with Debian's python3-rosbag, write_mcap.py and
/// write_db3.py from the specifications) put the 34 real KITTI 00 scans of ../shared into
/// a bag once per test binary; tests that need one skip (fail under CI=true) when
/// ../shared or the writer's Python modules are missing.

#include <filesystem>
#include <optional>
#include <string>

namespace lidarpr::testing {

/// The recording `writer` (a script in tests/rosbag) makes with `arguments` (its options
/// after --shared and --out), written as `file_name` in a folder that lives as long as
/// the test binary; the same call returns the same file without writing it again.
/// nullopt when it cannot be written here, with the reason in `why`: the caller skips.
/// A writer that runs and fails is a test failure (thrown as std::runtime_error with its
/// output).
std::optional<std::filesystem::path> written_recording(const std::string& writer,
                                                       const std::string& arguments,
                                                       const std::string& file_name,
                                                       std::string& why);

/// Why `writer` cannot write a recording here (no ../shared, or a Python module it imports
/// is missing), or nullopt when it can: the reason a test skips with.
std::optional<std::string> why_not_writable(const std::string& writer);

}  // namespace lidarpr::testing
