cmake_minimum_required(VERSION 3.18)
# C is enabled as well as CXX: PCL's VTK config references an MPI::MPI_C target.
project(lidarpr VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LIDARPR_BUILD_TESTS "Build the GoogleTest suites (run with ctest)" ON)
option(LIDARPR_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(LIDARPR_WERROR "Treat warnings in lidarpr's own code as errors (CI turns this on)" OFF)
option(LIDARPR_USE_CCACHE "Use ccache when it is installed" ON)
# PCL and OpenCV serve a few features only (RANSAC ground removal, ICP verification, PCD
# writing; PNG images, resizing and rotating projections). A build for a machine without
# them (scripts/device_check.sh on a GPU machine) turns them off; each such feature then
# fails with a message that names the build option.
option(LIDARPR_WITH_PCL "Build the features that need PCL" ON)
option(LIDARPR_WITH_OPENCV "Build the features that need OpenCV" ON)
# Ceres (libceres-dev) serves the pose graph (src/posegraph) only; a build without it has no
# posegraph library and keeps everything else.
option(LIDARPR_WITH_CERES "Build the pose graph (needs Ceres)" ON)
# ROS bags (dataset.format rosbag: ROS 1 .bag, MCAP, ROS 2 .db3) need bzip2, lz4, zstd and
# sqlite3; a build without them refuses the format with a message naming this option.
option(LIDARPR_WITH_ROSBAG "Read ROS bags (needs libbz2, liblz4, libzstd, libsqlite3)" ON)
# LibTorch's c10d Gloo header includes Gloo's own headers, which some LibTorch packages (pip
# wheels) may not ship; without them a CUDA build keeps NCCL and leaves Gloo out.
option(LIDARPR_BUILD_PYTHON "Build the `lidarpr` Python package when pybind11 is found" ON)
option(LIDARPR_WITH_GLOO "Build c10d's Gloo backend (CPU data-parallel training)" ON)
# A folder made by scripts/device_bundle.sh: Debian's headers and static libraries of every
# other dependency, for a machine where only a compiler, CMake and a LibTorch are installed.
set(LIDARPR_DEPS_BUNDLE "" CACHE PATH "Dependency bundle of scripts/device_bundle.sh (empty: the system's packages)")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LidarprWarnings)
include(LidarprHeaders)
include(LidarprDependencies)
include(LidarprVersion)

if(LIDARPR_USE_CCACHE)
  find_program(LIDARPR_CCACHE ccache)
  if(LIDARPR_CCACHE)
    set(CMAKE_C_COMPILER_LAUNCHER "${LIDARPR_CCACHE}")
    set(CMAKE_CXX_COMPILER_LAUNCHER "${LIDARPR_CCACHE}")
  endif()
endif()

add_subdirectory(src)
include(LidarprInstall)
if(LIDARPR_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(LIDARPR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(LIDARPR_BUILD_BENCHMARKS)
  if(NOT LIDARPR_BUILD_TESTS)
    message(FATAL_ERROR "LIDARPR_BUILD_BENCHMARKS=ON needs LIDARPR_BUILD_TESTS=ON: some "
                        "benchmarks reuse the test helpers (temporary folders, fixtures)")
  endif()
  add_subdirectory(benchmarks)
endif()
