# recognition: online place recognition for a SLAM system (PlaceRecognizer): a scan
# describer (the place model over one projection), the map of places and its FAISS index,
# the loop-closure policy and geometric verification. No YAML, no CLI, no run folders:
# a robot's process links it directly (installed as part of lidarpr::lidarpr).
add_library(lidarpr_recognition STATIC
  geometric_verification_pcl.cpp
  model_scan_describer.cpp
  odometry_drift.cpp
  place_map.cpp
  place_recognizer.cpp
  threshold_calibration.cpp)
target_link_libraries(lidarpr_recognition
  PUBLIC lidarpr::eval lidarpr::model lidarpr::projection lidarpr::data lidarpr::core
         Eigen3::Eigen
  PRIVATE faiss ${PCL_REGISTRATION_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
          ${PCL_SEARCH_LIBRARIES} ${PCL_COMMON_LIBRARIES})
lidarpr_set_warnings(lidarpr_recognition)

# PCL stays inside geometric_verification_pcl.cpp (as in projection/).
# GCC 12 reports a false -Warray-bounds inside Eigen's SSE loads when PCL's registration
# templates are instantiated here; it is not lidarpr's code, so it is silenced for this file.
set(lidarpr_recognition_pcl_options ${PCL_DEFINITIONS} -Wno-array-bounds)
foreach(dir IN LISTS PCL_INCLUDE_DIRS)
  if(NOT dir IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
    list(APPEND lidarpr_recognition_pcl_options -isystem ${dir})
  endif()
endforeach()
set_source_files_properties(geometric_verification_pcl.cpp
                            PROPERTIES COMPILE_OPTIONS "${lidarpr_recognition_pcl_options}")
add_library(lidarpr::recognition ALIAS lidarpr_recognition)
