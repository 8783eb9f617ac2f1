#pragma once
/// \file
/// Where the benchmarks find ../shared/data (real KITTI and NCLT samples): LIDARPR_SHARED_DIR
/// when set, else beside the checkout; nullopt without one (the benchmark skips).

#include <cstdlib>
#include <filesystem>
#include <optional>

namespace lidarpr::bench {

inline std::optional<std::filesystem::path> shared_data() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("LIDARPR_SHARED_DIR")) {
    if (fs::is_directory(fs::path(env) / "data")) return fs::path(env) / "data";
  }
  const fs::path candidate = fs::path(LIDARPR_SOURCE_DIR).parent_path() / "shared" / "data";
  if (fs::is_directory(candidate)) return candidate;
  return std::nullopt;
}

}  // namespace lidarpr::bench
