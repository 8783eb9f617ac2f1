# projection: preprocessing (ROI, ground removal, voxels, curvature), the four 2-D
# projections (BEV, polar, range, front view) and the projection-tensor cache.
add_library(lidarpr_projection STATIC
  beam_table.cpp
  cache_builder.cpp
  cache_file.cpp
  cache_key.cpp
  curvature.cpp
  half.cpp
  image_ops.cpp
  names.cpp
  pipeline.cpp
  preprocess.cpp
  preview.cpp
  scan_statistics.cpp
  projector.cpp
  sequence_source.cpp
  ground_plane_pcl.cpp)
target_link_libraries(lidarpr_projection
  PUBLIC lidarpr::core lidarpr::data
  PRIVATE nanoflann::nanoflann ${OpenCV_LIBS})
target_include_directories(lidarpr_projection SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
lidarpr_set_warnings(lidarpr_projection)

# PCL (RANSAC ground plane) stays inside ground_plane_pcl.cpp: its include paths and
# definitions are attached to that file only (PCL is found in cmake/LidarprDependencies.cmake).
set(lidarpr_pcl_options ${PCL_DEFINITIONS})
foreach(dir IN LISTS PCL_INCLUDE_DIRS)
  # -isystem on the compiler's own folders (/usr/include) breaks #include_next in <cmath>.
  if(NOT dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
    list(APPEND lidarpr_pcl_options -isystem ${dir})
  endif()
endforeach()
set_source_files_properties(ground_plane_pcl.cpp PROPERTIES COMPILE_OPTIONS "${lidarpr_pcl_options}")
target_link_libraries(lidarpr_projection PRIVATE ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_COMMON_LIBRARIES})
add_library(lidarpr::projection ALIAS lidarpr_projection)
