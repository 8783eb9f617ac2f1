# recognition: online place recognition for a SLAM system (PlaceRecognizer): a scan
# describer (the place model over one projection, Scan Context, or an ensemble of them), the
# map of places and its FAISS index, the loop-closure policy and geometric verification. No
# YAML, no CLI, no run folders: a robot's process links it directly, as the installed
# lidarpr::recognition (cmake/LidarprInstall.cmake).
add_library(lidarpr_recognition STATIC
  accept_rule.cpp
  geometric_verification.cpp
  gicp.cpp
  ensemble_scan_describer.cpp
  model_scan_describer.cpp
  odometry_drift.cpp
  map_ground_truth.cpp
  map_index.cpp
  ivf_training.cpp
  place_map.cpp
  place_recognizer.cpp
  relocalizer.cpp
  row_store.cpp
  scan_context_scan_describer.cpp
  scan_describer.cpp
  threshold_calibration.cpp
  verification_cloud_file.cpp)
target_link_libraries(lidarpr_recognition
  PUBLIC lidarpr::bank lidarpr::model lidarpr::projection lidarpr::scancontext lidarpr::data
         lidarpr::core Eigen3::Eigen
  PRIVATE faiss)
lidarpr_set_warnings(lidarpr_recognition)

if(LIDARPR_WITH_PCL)
  # PCL stays inside geometric_verification_pcl.cpp (as in projection/).
  # GCC 12 reports a false -Warray-bounds inside Eigen's SSE loads when PCL's registration
  # templates are instantiated here; it is not lidarpr's code, so it is silenced for this file.
  lidarpr_pcl_source(lidarpr_recognition geometric_verification_pcl.cpp -Wno-array-bounds)
  target_link_libraries(lidarpr_recognition PRIVATE
    ${PCL_REGISTRATION_LIBRARIES} ${PCL_FILTERS_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
    ${PCL_SEARCH_LIBRARIES} ${PCL_COMMON_LIBRARIES})
else()
  target_sources(lidarpr_recognition PRIVATE geometric_verification_without_pcl.cpp)
endif()
add_library(lidarpr::recognition ALIAS lidarpr_recognition)
# Header-only part others include without linking recognition: loop_config.h.
lidarpr_headers(recognition DEPENDS lidarpr::core)
