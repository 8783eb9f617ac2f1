# core: errors, files (atomic write, NPY), checksums, RNG, logging, allocator settings,
# progress, run folders.
# No YAML, no CLI, no torch: every other module may depend on it.
add_library(lidarpr_core STATIC
  atomic_file.cpp
  build_features.cpp
  checksum.cpp
  crc32.cpp
  csv.cpp
  distribution.cpp
  error.cpp
  file_lock.cpp
  float_buffer.cpp
  logging.cpp
  memory.cpp
  npy.cpp
  npz.cpp
  progress.cpp
  rng.cpp
  run_directory.cpp
  serial_worker.cpp
  ${LIDARPR_VERSION_CPP})
add_dependencies(lidarpr_core lidarpr_version_info)
set_source_files_properties(${LIDARPR_VERSION_CPP} PROPERTIES GENERATED TRUE)
target_include_directories(lidarpr_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                              $<INSTALL_INTERFACE:include/lidarpr>)
target_link_libraries(lidarpr_core
  PUBLIC fmt::fmt spdlog::spdlog Threads::Threads
  PRIVATE lidarpr_xxhash)
# Which optional dependencies the build has (core/build_features.h), for every module.
target_compile_definitions(lidarpr_core PUBLIC
  LIDARPR_HAVE_PCL=$<BOOL:${LIDARPR_WITH_PCL}> LIDARPR_HAVE_OPENCV=$<BOOL:${LIDARPR_WITH_OPENCV}>
  LIDARPR_HAVE_CERES=$<BOOL:${LIDARPR_WITH_CERES}>)
# ROS bags concern the data module and --version only: one private definition, so that the
# option does not change every other file's flags.
target_compile_definitions(lidarpr_core PRIVATE LIDARPR_HAVE_ROSBAG=$<BOOL:${LIDARPR_WITH_ROSBAG}>)
lidarpr_set_warnings(lidarpr_core)
add_library(lidarpr::core ALIAS lidarpr_core)
