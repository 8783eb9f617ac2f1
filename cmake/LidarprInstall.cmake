# `cmake --install build [--prefix DIR]` installs the libraries, their headers, the lidarpr
# executable and a CMake package: find_package(lidarpr) gives lidarpr::lidarpr (every
# library; a SLAM system uses recognition/place_recognizer.h) and one target per module
# (lidarpr::recognition, lidarpr::experiment, ...). examples/loop_closure builds against it.
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)

set(LIDARPR_INSTALLED_LIBRARIES
  core config data scancontext sim sim_pcd projection distributed model train eval describe
  recognition
  experiment
  # the header-only parts (cmake/LidarprHeaders.cmake) the libraries above link
  data_headers describe_headers eval_headers model_headers projection_headers recognition_headers
  scancontext_headers sim_headers train_headers distributed_headers)
foreach(module IN LISTS LIDARPR_INSTALLED_LIBRARIES)
  set_target_properties(lidarpr_${module} PROPERTIES EXPORT_NAME ${module})
endforeach()
# The umbrella target a robot's process links.
add_library(lidarpr_all INTERFACE)
target_link_libraries(lidarpr_all INTERFACE lidarpr_recognition lidarpr_experiment)
set_target_properties(lidarpr_all PROPERTIES EXPORT_NAME lidarpr)
add_library(lidarpr::lidarpr ALIAS lidarpr_all)

list(TRANSFORM LIDARPR_INSTALLED_LIBRARIES PREPEND lidarpr_ OUTPUT_VARIABLE lidarpr_targets)
install(TARGETS ${lidarpr_targets} lidarpr_all EXPORT lidarprTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lidarpr)
install(TARGETS lidarpr RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lidarpr
        FILES_MATCHING PATTERN "*.h"
        PATTERN "apps" EXCLUDE)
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
