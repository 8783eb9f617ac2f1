# `cmake --install build [--prefix DIR]` installs the libraries, the public headers, the
# lidarpr executable and a CMake package: find_package(lidarpr) gives one target per module,
# lidarpr::<module>, and lidarpr::lidarpr, which links every library.
#
# What a robot links, stated here only (README.md, docs/loop.md, lidarprConfig.cmake.in and
# examples/loop_closure point here):
# - lidarpr::recognition to build its recognizer in code: the modules that recognition links
#   (docs/architecture.md's edge list) and none of yaml-cpp, config, the evaluator, sim, train
#   or experiment;
# - lidarpr::recognizer_factory to build it from a lidarpr YAML config (recognition and config:
#   yaml-cpp and the config structs' headers, still none of the evaluator, sim, train or
#   experiment libraries).
# Their headers are LIDARPR_ROBOT_HEADERS below, checked to reach no experiment, trainer,
# simulator or aggregate config header. examples/loop_closure links lidarpr::recognizer_factory
# (ctest Install.ExampleBuildsAgainstTheInstalledPackage builds and runs it both ways).
# lidarpr::lidarpr is for a program that wants every module (the experiment stages, the
# evaluator, the pose graph).
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)

set(LIDARPR_INSTALLED_LIBRARIES
  core config data scancontext sim sim_pcd projection distributed model train bank eval describe
  recognition recognizer_factory
  experiment
  # the header-only parts (cmake/LidarprHeaders.cmake) the libraries above link
  bank_headers data_headers describe_headers eval_headers model_headers projection_headers recognition_headers
  scancontext_headers sim_headers train_headers distributed_headers posegraph_headers)
if(LIDARPR_WITH_CERES)
  list(APPEND LIDARPR_INSTALLED_LIBRARIES posegraph)
endif()
if(LIDARPR_WITH_ROSBAG)
  list(APPEND LIDARPR_INSTALLED_LIBRARIES rosbag)
endif()
foreach(module IN LISTS LIDARPR_INSTALLED_LIBRARIES)
  set_target_properties(lidarpr_${module} PROPERTIES EXPORT_NAME ${module})
endforeach()
# lidarpr::lidarpr: every library (recognition, experiment and what they link; posegraph in a
# build with Ceres). Not what a robot links: see the top of this file.
add_library(lidarpr_all INTERFACE)
target_link_libraries(lidarpr_all INTERFACE lidarpr_recognition lidarpr_experiment)
if(LIDARPR_WITH_CERES)
  target_link_libraries(lidarpr_all INTERFACE lidarpr_posegraph)
endif()
set_target_properties(lidarpr_all PROPERTIES EXPORT_NAME lidarpr)
add_library(lidarpr::lidarpr ALIAS lidarpr_all)

list(TRANSFORM LIDARPR_INSTALLED_LIBRARIES PREPEND lidarpr_ OUTPUT_VARIABLE lidarpr_targets)
# Users include <lidarpr/recognition/place_recognizer.h>; the headers themselves include
# each other as "data/scan.h", so include/lidarpr is on the path as well.
install(TARGETS ${lidarpr_targets} lidarpr_all EXPORT lidarprTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${CMAKE_INSTALL_INCLUDEDIR}/lidarpr)
install(TARGETS lidarpr RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The public surface: these headers and what they include, nothing else (no *_impl.h, no
# schemas, no CLI, no trainer or describe internals). The bindings of python/ use only it.
# A robot's part first (see the top of this file), then what the Python package and a
# program over every module add: the config loader and the experiment's replay.
set(LIDARPR_ROBOT_HEADERS
  core/error.h core/memory.h core/version.h
  data/scan.h data/scan_readers.h data/sensor_model.h data/poses.h data/scan_listing.h
  recognition/place_recognizer.h recognition/model_scan_describer.h
  recognition/scan_context_scan_describer.h recognition/ensemble_scan_describer.h
  recognition/relocalizer.h
  recognition/threshold_calibration.h recognition/odometry_drift.h
  recognizer_factory/recognizer_factory.h)
set(LIDARPR_PUBLIC_HEADERS ${LIDARPR_ROBOT_HEADERS}
  core/checksum.h core/parallel_for.h core/threads.h
  data/open_sequence.h data/sequence.h data/ground_truth.h
  projection/pipeline.h projection/cache_file.h projection/cache_key.h
  scancontext/scan_context.h
  model/model_config.h model/place_model.h
  bank/bank.h bank/describer_identity.h bank/ensemble_bank.h eval/evaluate.h
  eval/ensemble_evaluation.h eval/report.h
  config/experiment.h experiment/loop_replay.h experiment/loop_calibration.h
  eval/trajectory_error.h
  posegraph/pose_graph_config.h)
if(LIDARPR_WITH_CERES)
  list(APPEND LIDARPR_PUBLIC_HEADERS posegraph/pose_graph.h posegraph/information.h)
endif()

# lidarpr_header_closure(<out> <headers>...): the headers and every lidarpr header they
# include, transitively.
function(lidarpr_header_closure out)
  set(pending ${ARGN})
  set(closure "")
  while(pending)
    list(POP_FRONT pending header)
    if(header IN_LIST closure)
      continue()
    endif()
    list(APPEND closure ${header})
    file(STRINGS "${PROJECT_SOURCE_DIR}/src/${header}" includes REGEX "^#include \"[a-z_]+/")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" included "${line}")
      if(EXISTS "${PROJECT_SOURCE_DIR}/src/${included}")
        list(APPEND pending ${included})
      endif()
    endforeach()
  endwhile()
  set(${out} ${closure} PARENT_SCOPE)
endfunction()

lidarpr_header_closure(robot_closure ${LIDARPR_ROBOT_HEADERS})
foreach(header IN LISTS robot_closure)
  if(header MATCHES "^(experiment|train|sim|distributed|describe|eval)/" OR
     header MATCHES "^config/experiment")
    message(FATAL_ERROR "${header} is reached from a robot's headers (LIDARPR_ROBOT_HEADERS in "
                        "cmake/LidarprInstall.cmake): a robot links recognition or "
                        "recognizer_factory, which must not bring it along")
  endif()
endforeach()
list(LENGTH robot_closure robot_count)
lidarpr_header_closure(LIDARPR_INSTALLED_HEADERS ${LIDARPR_PUBLIC_HEADERS})
foreach(header IN LISTS LIDARPR_INSTALLED_HEADERS)
  get_filename_component(folder ${header} DIRECTORY)
  install(FILES "${PROJECT_SOURCE_DIR}/src/${header}"
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lidarpr/${folder})
endforeach()
list(LENGTH LIDARPR_INSTALLED_HEADERS installed_count)
message(STATUS "lidarpr: ${installed_count} public headers are installed, ${robot_count} of them "
               "a robot's")
install(EXPORT lidarprTargets NAMESPACE lidarpr::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarpr)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/lidarprConfig.cmake.in
  ${PROJECT_BINARY_DIR}/lidarprConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarpr)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lidarprConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/lidarprConfig.cmake
              ${PROJECT_BINARY_DIR}/lidarprConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lidarpr)
