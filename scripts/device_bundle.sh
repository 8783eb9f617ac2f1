#!/usr/bin/env bash
# Packs what lidarpr needs besides a compiler, CMake and LibTorch into one archive, from
# this Debian 12 machine's installed packages: the headers and static libraries of
# yaml-cpp, fmt, spdlog, CLI11, nlohmann-json, Eigen, nanoflann, xxHash, faiss (with the
# reference BLAS / LAPACK and libgfortran), GoogleTest and Gloo's headers. A machine that has
# none of Debian's packages (the GPU machine of scripts/device_check.sh) builds lidarpr with
# `-DLIDARPR_DEPS_BUNDLE=<folder> -DLIDARPR_WITH_PCL=OFF -DLIDARPR_WITH_OPENCV=OFF`
# (cmake/LidarprBundle.cmake). Static archives, so nothing on that machine has to match
# Debian's shared libraries; the archives are GCC 12 builds (cxx11 ABI), which link with GCC 12
# or newer.
#
#   bash scripts/device_bundle.sh [ARCHIVE]     (default: .cache/device-bundle.tar.xz)
#
# Prints the archive's size and the size unpacked. Fails, naming the package, when one is
# not installed (bash scripts/install_deps.sh installs them all).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
archive="${1:-${repo}/.cache/device-bundle.tar.xz}"
multiarch="$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)"
gcc_lib="$(dirname "$(gcc -print-libgcc-file-name)")"

work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
bundle="${work}/device-bundle"
mkdir -p "${bundle}/include" "${bundle}/lib"

version_of() {
  dpkg-query -W -f='${Version}' "$1" 2>/dev/null || {
    echo "device_bundle.sh: Debian package $1 is not installed (bash scripts/install_deps.sh)" >&2
    exit 1
  }
}

# header <package> <path under /usr/include>...
header() {
  local package="$1"
  shift
  echo "${package} $(version_of "${package}") include: $*" >>"${bundle}/MANIFEST.txt"
  for path in "$@"; do
    [[ -e "/usr/include/${path}" ]] || {
      echo "device_bundle.sh: /usr/include/${path} (package ${package}) is missing" >&2
      exit 1
    }
    cp -a "/usr/include/${path}" "${bundle}/include/"
  done
}

# archive <package> <static library path> [name in lib/]
static_lib() {
  local package="$1" path="$2" name="${3:-$(basename "$2")}"
  [[ -f "${path}" ]] || {
    echo "device_bundle.sh: ${path} (package ${package}) is missing" >&2
    exit 1
  }
  echo "${package} $(version_of "${package}") lib: ${name} <- ${path}" >>"${bundle}/MANIFEST.txt"
  cp -L "${path}" "${bundle}/lib/${name}"
}

lib="/usr/lib/${multiarch}"
echo "# lidarpr dependency bundle, made by scripts/device_bundle.sh on $(date -u +%F) from Debian $(cat /etc/debian_version)" >"${bundle}/MANIFEST.txt"
echo "# compiler of the archives: $(gcc --version | head -1)" >>"${bundle}/MANIFEST.txt"
header libyaml-cpp-dev yaml-cpp
static_lib libyaml-cpp-dev "${lib}/libyaml-cpp.a"
header libfmt-dev fmt
header libspdlog-dev spdlog
header libcli11-dev CLI
header nlohmann-json3-dev nlohmann
header libeigen3-dev eigen3
header libnanoflann-dev nanoflann.hpp
header libxxhash-dev xxhash.h xxh3.h
static_lib libxxhash-dev "${lib}/libxxhash.a"
header libfaiss-dev faiss
static_lib libfaiss-dev "${lib}/libfaiss.a"
# The reference implementations, not OpenBLAS: small, and enough for the tests' flat indexes.
static_lib libblas-dev "${lib}/blas/libblas.a"
static_lib liblapack-dev "${lib}/lapack/liblapack.a"
static_lib libgfortran-12-dev "${gcc_lib}/libgfortran.a"
static_lib libgcc-12-dev "${gcc_lib}/libquadmath.a"
header libgtest-dev gtest
header libgmock-dev gmock
static_lib libgtest-dev "${lib}/libgtest.a"
static_lib libgtest-dev "${lib}/libgtest_main.a"
static_lib libgmock-dev "${lib}/libgmock.a"
# c10d's ProcessGroupGloo.hpp includes Gloo's headers; a LibTorch that ships its own wins
# (its include folder comes first).
header libgloo-dev gloo

mkdir -p "$(dirname "${archive}")"
tmp_archive="${archive}.partial"
tar -C "${work}" -cJf "${tmp_archive}" device-bundle
mv "${tmp_archive}" "${archive}"
echo "device_bundle.sh: ${archive}: $(du -h "${archive}" | cut -f1) ($(du -sh "${bundle}" | cut -f1) unpacked)"
