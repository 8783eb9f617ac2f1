#!/usr/bin/env bash
# Installs every build and test dependency of lidarpr from Debian's archive (Debian 12).
# Idempotent: packages already present are left alone. Run as root (or with sudo).
set -euo pipefail

PACKAGES=(
  # toolchain and test frameworks
  build-essential cmake git ccache pkg-config libgtest-dev libgmock-dev libbenchmark-dev
  clang-format
  # core libraries
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev libxxhash-dev
  libeigen3-dev libnanoflann-dev
  # the pose graph's solver (src/posegraph; LIDARPR_WITH_CERES=OFF builds without it)
  libceres-dev
  # ROS bags (src/rosbag): bz2 / lz4 chunks of ROS 1 bags, lz4 / zstd of MCAP, sqlite3 of ROS 2
  libbz2-dev liblz4-dev libzstd-dev libsqlite3-dev
  # point clouds, images, retrieval, deep learning
  libpcl-dev libopencv-dev libfaiss-dev libopenblas-dev libtorch-dev
  # static reference BLAS / LAPACK for the GPU machines' dependency bundle (scripts/device_bundle.sh)
  libblas-dev liblapack-dev
  # the Gloo headers that LibTorch's c10d ProcessGroupGloo.hpp includes (data-parallel training)
  libgloo-dev
  # Python side: DINOv3 export script, numpy and scipy cross-checks in tests
  python3 python3-torch python3-numpy python3-sklearn python3-scipy
  # the `lidarpr` Python package (pybind11) and its tests: pytest, faiss to read banks'
  # index.faiss, matplotlib for the examples, mypy's stubtest for the stubs (Python.Stubs)
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-faiss python3-matplotlib
  python3-mypy
  # the ROS bag tests: bags written by ROS's own Python writer (python3-rosbag, its lz4
  # codec and message classes) and MCAP chunks compressed with zstandard and lz4
  python3-rosbag python3-roslz4 python3-sensor-msgs python3-nav-msgs python3-geometry-msgs
  python3-tf2-msgs python3-zstandard python3-lz4
  # `pip install .` and the wheel, checked in a virtual environment (Install.PipAndWheel)
  python3-venv python3-pip python3-build
)

missing=()
for package in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "${package}" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("${package}")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install_deps.sh: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

# Only installing needs root: a user whose machine has everything goes on without sudo.
if [[ ${EUID} -ne 0 ]]; then
  if command -v sudo >/dev/null 2>&1; then
    exec sudo --preserve-env=DEBIAN_FRONTEND bash "$0" "$@"
  fi
  echo "install_deps.sh: ${#missing[@]} packages are missing (${missing[*]}): run as root" \
    "or with sudo (apt-get needs it)" >&2
  exit 1
fi

echo "install_deps.sh: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
