#pragma once
/// \file
/// Build identity, stamped at build time (cmake/generate_version.cmake).

#include <string>

namespace lidarpr {

struct VersionInfo {
  const char* version;        ///< lidarpr's own version, e.g. "0.1.0"
  const char* git_hash;       ///< `git describe --always --dirty` of the built tree
  const char* torch_version;  ///< LibTorch that CMake found
  bool torch_cuda;            ///< whether that LibTorch was built with CUDA
};

const VersionInfo& version_info();

/// One line: "lidarpr 0.1.0 (git abc123, Torch 1.13.1, CPU build; PCL, OpenCV, Ceres)".
std::string version_string();

}  // namespace lidarpr
