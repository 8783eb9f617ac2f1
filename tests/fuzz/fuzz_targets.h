#pragma once
/// \file
/// Fuzz targets: one per reader of untrusted files. Each turns one input (the bytes of a
/// file) into a call of the reader, in a scratch folder of its own; a lidarpr::Error is the
/// expected answer to a bad input, anything else (another exception, a crash, a runaway
/// allocation, a hang) is a finding.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace lidarpr::fuzz {

struct FuzzTarget {
  std::string name;
  /// Valid inputs the mutations start from (built in code, so they follow the formats).
  std::vector<std::string> seeds;
  /// Reads `input` as the target's file, inside `scratch` (an empty folder it may use).
  std::function<void(const std::string& input, const std::filesystem::path& scratch)> run;
  bool text = false;  ///< A text format: mutations also rewrite numbers and brackets
};

/// Every target, in a fixed order. Building the seeds writes into `scratch`.
std::vector<FuzzTarget> fuzz_targets(const std::filesystem::path& scratch);

}  // namespace lidarpr::fuzz
