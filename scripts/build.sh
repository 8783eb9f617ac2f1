#!/usr/bin/env bash
# Configures and builds lidarpr in ./build (Release). Extra arguments go to CMake, e.g.
#   bash scripts/build.sh -DCMAKE_PREFIX_PATH=/opt/libtorch   (an official CUDA LibTorch)
# LIDARPR_WERROR=ON turns warnings in lidarpr's own code into errors (CI does this).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${LIDARPR_BUILD_DIR:-build}
cmake -S . -B "${BUILD_DIR}" -DCMAKE_BUILD_TYPE=Release \
  -DLIDARPR_WERROR="${LIDARPR_WERROR:-OFF}" "$@"
cmake --build "${BUILD_DIR}" -j "$(nproc)"
