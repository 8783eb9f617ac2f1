#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh -DLIDARPR_BUILD_TESTS=ON
ctest --test-dir "${LIDARPR_BUILD_DIR:-build}" --output-on-failure -j "$(nproc)"
