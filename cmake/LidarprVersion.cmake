# The version text (project version, git hash, Torch version) is regenerated at every build,
# so `lidarpr --version` names the commit that was actually compiled.
set(LIDARPR_VERSION_CPP "${CMAKE_BINARY_DIR}/generated/version_info.cpp")
add_custom_target(lidarpr_version_info
  COMMAND ${CMAKE_COMMAND}
          -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DOUTPUT=${LIDARPR_VERSION_CPP}
          -DPROJECT_VERSION=${PROJECT_VERSION}
          -DTORCH_VERSION=${Torch_VERSION}
          -DTORCH_CUDA=${LIDARPR_TORCH_CUDA}
          -P ${CMAKE_SOURCE_DIR}/cmake/generate_version.cmake
  BYPRODUCTS ${LIDARPR_VERSION_CPP}
  COMMENT "Stamping version info"
  VERBATIM)
