# Every third-party dependency is found here, once, with a message that says how to get
# it. scripts/install_deps.sh installs all of them from Debian's archive.

macro(lidarpr_require_package name hint)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "lidarpr needs ${name} but CMake could not find it.\n"
                        "  Install it with: sudo bash scripts/install_deps.sh (${hint}),\n"
                        "  or point CMAKE_PREFIX_PATH at your own build.")
  endif()
endmacro()

find_package(Threads REQUIRED)
# faiss links OpenMP, whose imported target must exist before faiss's config is read.
lidarpr_require_package(OpenMP "libgomp, part of gcc")
if(LIDARPR_DEPS_BUNDLE)
  include(LidarprBundle)
else()
  lidarpr_require_package(yaml-cpp "libyaml-cpp-dev")
  lidarpr_require_package(fmt "libfmt-dev")
  lidarpr_require_package(spdlog "libspdlog-dev")
  lidarpr_require_package(CLI11 "libcli11-dev")
  lidarpr_require_package(nlohmann_json "nlohmann-json3-dev")
  lidarpr_require_package(Eigen3 "libeigen3-dev")
  lidarpr_require_package(nanoflann "libnanoflann-dev")
  lidarpr_require_package(faiss "libfaiss-dev")
  # xxHash ships no CMake config in Debian; wrap it in an imported target.
  find_path(XXHASH_INCLUDE_DIR xxhash.h)
  find_library(XXHASH_LIBRARY NAMES xxhash)
  if(NOT XXHASH_INCLUDE_DIR OR NOT XXHASH_LIBRARY)
    message(FATAL_ERROR "lidarpr needs xxHash (libxxhash-dev): sudo bash scripts/install_deps.sh")
  endif()
  add_library(lidarpr_xxhash INTERFACE IMPORTED)
  target_include_directories(lidarpr_xxhash SYSTEM INTERFACE "${XXHASH_INCLUDE_DIR}")
  target_link_libraries(lidarpr_xxhash INTERFACE "${XXHASH_LIBRARY}")
endif()
if(LIDARPR_WITH_OPENCV)
  lidarpr_require_package(OpenCV "libopencv-dev" COMPONENTS core imgproc imgcodecs)
else()
  message(STATUS "lidarpr: built without OpenCV (LIDARPR_WITH_OPENCV=OFF): no PNG plots or "
                 "previews, no resizing or BEV rotation of projections")
endif()
if(LIDARPR_WITH_PCL)
  lidarpr_require_package(PCL "libpcl-dev" COMPONENTS common io sample_consensus filters registration)
else()
  message(STATUS "lidarpr: built without PCL (LIDARPR_WITH_PCL=OFF): RANSAC ground removal, "
                 "ICP/GICP verification and PCD writing fail with a message")
endif()

if(LIDARPR_WITH_CERES)
  lidarpr_require_package(Ceres "libceres-dev")
else()
  message(STATUS "lidarpr: built without Ceres (LIDARPR_WITH_CERES=OFF): no pose graph "
                 "(src/posegraph)")
endif()

if(LIDARPR_WITH_ROSBAG)
  # ROS 1 bags' chunks are bz2 or lz4, MCAP's lz4 or zstd; ROS 2 bags are sqlite3 files.
  lidarpr_require_package(BZip2 "libbz2-dev")
  lidarpr_require_package(SQLite3 "libsqlite3-dev")
  # lz4 and zstd ship no CMake config in Debian: imported targets, as lidarprConfig.cmake
  # makes them again for a user of the installed package.
  foreach(codec IN ITEMS lz4 zstd)
    find_path(LIDARPR_${codec}_INCLUDE_DIR ${codec}.h)
    find_library(LIDARPR_${codec}_LIBRARY NAMES ${codec})
    if(NOT LIDARPR_${codec}_INCLUDE_DIR OR NOT LIDARPR_${codec}_LIBRARY)
      message(FATAL_ERROR "lidarpr's ROS bag reader needs lib${codec} (lib${codec}-dev): sudo "
                          "bash scripts/install_deps.sh, or -DLIDARPR_WITH_ROSBAG=OFF")
    endif()
    add_library(lidarpr_${codec} INTERFACE IMPORTED)
    target_include_directories(lidarpr_${codec} SYSTEM INTERFACE "${LIDARPR_${codec}_INCLUDE_DIR}")
    target_link_libraries(lidarpr_${codec} INTERFACE "${LIDARPR_${codec}_LIBRARY}")
  endforeach()
else()
  message(STATUS "lidarpr: built without ROS bags (LIDARPR_WITH_ROSBAG=OFF): dataset.format "
                 "rosbag fails with a message")
endif()

# LibTorch: Debian's CPU build by default; an official CUDA LibTorch replaces it when its
# folder is given through CMAKE_PREFIX_PATH.
lidarpr_require_package(Torch "libtorch-dev, or an official LibTorch via CMAKE_PREFIX_PATH")
if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
  message(FATAL_ERROR
    "The LibTorch at ${Torch_DIR} was built with the pre-cxx11 ABI (_GLIBCXX_USE_CXX11_ABI=0).\n"
    "  lidarpr and its other dependencies (PCL, OpenCV, yaml-cpp from Debian) use the cxx11 ABI,\n"
    "  and mixing the two fails at link time. Download the 'cxx11 ABI' variant of LibTorch.")
endif()
set(LIDARPR_TORCH_CUDA OFF)
if(TORCH_CUDA_LIBRARIES OR CAFFE2_USE_CUDA)
  set(LIDARPR_TORCH_CUDA ON)
endif()
message(STATUS "lidarpr: Torch ${Torch_VERSION} from ${Torch_DIR} (CUDA: ${LIDARPR_TORCH_CUDA})")

set(LIDARPR_PYTHON_FOR_TOOLS "/usr/bin/python3" CACHE FILEPATH
    "Python with torch and numpy, used by the export script and by tests that cross-check with numpy")

# lidarpr_source_if(<target> <option> <source> <stand-in>): a module's file that needs an
# optional dependency, or, in a build without it, the stand-in that fails with a message.
function(lidarpr_source_if target option source stand_in)
  if(${option})
    target_sources(${target} PRIVATE ${source})
  else()
    target_sources(${target} PRIVATE ${stand_in})
  endif()
endfunction()

# lidarpr_pcl_source(<target> <source> [compile options...]): adds the one file of a module
# that includes PCL, with PCL's include paths and definitions on that file only (its headers
# drag in Boost and heavy templates).
function(lidarpr_pcl_source target source)
  set(options ${PCL_DEFINITIONS} ${ARGN})
  foreach(dir IN LISTS PCL_INCLUDE_DIRS)
    # -isystem on the compiler's own folders (/usr/include) breaks #include_next in <cmath>.
    if(NOT dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
      list(APPEND options -isystem ${dir})
    endif()
  endforeach()
  target_sources(${target} PRIVATE ${source})
  set_source_files_properties(${source} PROPERTIES COMPILE_OPTIONS "${options}")
endfunction()
