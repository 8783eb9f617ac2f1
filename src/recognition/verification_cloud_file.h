#pragma once
/// \file
/// The clouds a place map keeps for geometric verification, and their file (clouds.bin of a
/// saved map):
///   "LPRCLD01" | u64 entries | per entry: u64 points, points x float32[3]
///   | u64 XXH3-64 of every byte before it
/// An entry without a cloud has 0 points.

#include <cstddef>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

namespace lidarpr::recognition {

/// A cloud kept for verification: x, y, z of point i at xyz[3 * i .. 3 * i + 2] [m],
/// in the sensor frame of its scan.
struct VerificationCloud {
  std::vector<float> xyz;
  /// Unit plane normal per point, laid out as xyz, for lidarpr's GICP (gicp.h); empty until
  /// computed (prepare_for_registration), and not saved: a loaded map recomputes them.
  std::vector<float> normals;
  std::size_t size() const { return xyz.size() / 3; }
};

/// Writes the clouds (nullptr: none kept for that entry) to `path` atomically.
void write_clouds(const std::filesystem::path& path,
                  const std::deque<std::shared_ptr<const VerificationCloud>>& clouds);

/// Reads a cloud file of `expected_entries` entries (std::nullopt where an entry has none).
/// Throws lidarpr::Error naming the file for another header, a checksum mismatch, another
/// count of entries, a cloud running past the end, bytes after the last one or a value that
/// is not finite; sizes are checked before anything is allocated.
std::vector<std::optional<VerificationCloud>> read_clouds(const std::filesystem::path& path,
                                                          std::size_t expected_entries);

}  // namespace lidarpr::recognition
