#!/usr/bin/env bash
# The README's main command: installs dependencies, builds, and runs the main job on the
# embedded defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
./build/lidarpr --version
./build/lidarpr config show
