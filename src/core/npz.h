#pragma once
/// \file
/// NumPy .npz archives as numpy.savez writes them: a ZIP of stored (uncompressed) .npy
/// entries, each named "<array>.npy". Entries carry a fixed 1980-01-01 timestamp, so one
/// content gives one file byte for byte. No ZIP64: an archive beyond 4 GiB is refused.

#include <filesystem>
#include <string>
#include <vector>

namespace lidarpr {

struct NpzEntry {
  std::string name;  ///< Array name, without ".npy" (numpy.load(...)[name])
  std::string npy;   ///< The array's .npy bytes (encode_npy)
};

/// The archive's bytes. Throws lidarpr::Error when it would need ZIP64.
std::string encode_npz(const std::vector<NpzEntry>& entries);

/// Writes the archive atomically.
void write_npz(const std::filesystem::path& path, const std::vector<NpzEntry>& entries);

}  // namespace lidarpr
