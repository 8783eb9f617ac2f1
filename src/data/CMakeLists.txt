# data: scans, sensor models, dataset readers, poses and ground-truth revisits.
add_library(lidarpr_data STATIC
  generic_sequence.cpp
  ground_truth.cpp
  helipr_sequence.cpp
  kitti_sequence.cpp
  nclt_sequence.cpp
  open_sequence.cpp
  pcd_reader.cpp
  poses.cpp
  record_file.cpp
  scan_listing.cpp
  scan_readers.cpp
  sensor_model.cpp
  sequence.cpp
  sequence_summary.cpp
  text_table.cpp)
target_link_libraries(lidarpr_data
  PUBLIC lidarpr::core Eigen3::Eigen
  PRIVATE nanoflann::nanoflann OpenMP::OpenMP_CXX ${PCL_LIBRARIES})
# PCL headers are included by pcd_reader.cpp only; SYSTEM keeps their warnings out of ours.
target_include_directories(lidarpr_data SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
lidarpr_set_warnings(lidarpr_data)
add_library(lidarpr::data ALIAS lidarpr_data)
