#pragma once
// Random-init DINOv3-architecture backbones for benchmarks, exported once by
// scripts/export_dinov3.py (seed 1024) and cached in $LIDARPR_BENCH_DIR (default: the system
// temp folder). Needs LIDARPR_PYTHON and LIDARPR_SOURCE_DIR from the build.
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace lidarpr::bench {

inline std::string backbone_file(const std::string& preset) {
  const char* dir = std::getenv("LIDARPR_BENCH_DIR");
  const std::string folder = dir ? dir : std::filesystem::temp_directory_path().string();
  const std::string path = fmt::format("{}/lidarpr-bench-{}.pt", folder, preset);
  if (!std::filesystem::exists(path)) {
    const std::string command = fmt::format(
        "'{}' '{}/scripts/export_dinov3.py' --random-init --preset {} --seed 1024 -o '{}' > "
        "/dev/null",
        LIDARPR_PYTHON, LIDARPR_SOURCE_DIR, preset, path);
    if (std::system(command.c_str()) != 0) throw std::runtime_error("export failed: " + command);
  }
  return path;
}

}  // namespace lidarpr::bench
