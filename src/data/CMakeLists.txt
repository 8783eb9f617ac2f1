# data: scans, sensor models, dataset readers, poses and ground-truth revisits.
add_library(lidarpr_data STATIC
  sensor_model.cpp)
target_link_libraries(lidarpr_data PUBLIC lidarpr::core Eigen3::Eigen)
lidarpr_set_warnings(lidarpr_data)
add_library(lidarpr::data ALIAS lidarpr_data)
