# data: scans, sensor models, dataset readers, poses and ground-truth revisits.
add_library(lidarpr_data STATIC
  generic_sequence.cpp
  ground_truth.cpp
  helipr_sequence.cpp
  kitti_sequence.cpp
  lzf.cpp
  nclt_sequence.cpp
  open_sequence.cpp
  pcd_header.cpp
  pcd_reader.cpp
  poses.cpp
  record_file.cpp
  scan_listing.cpp
  scan_readers.cpp
  sensor_model.cpp
  sequence.cpp
  sequence_summary.cpp
  stamped_frames.cpp
  text_table.cpp)
target_link_libraries(lidarpr_data
  PUBLIC lidarpr::core Eigen3::Eigen
  PRIVATE nanoflann::nanoflann OpenMP::OpenMP_CXX)
# ROS bags as sequences (dataset.format rosbag), or the stand-in that names the option.
if(LIDARPR_WITH_ROSBAG)
  target_sources(lidarpr_data PRIVATE point_cloud2_scan.cpp rosbag_sequence.cpp)
  target_link_libraries(lidarpr_data PRIVATE lidarpr::rosbag)
else()
  target_sources(lidarpr_data PRIVATE rosbag_sequence_without_rosbag.cpp)
endif()
# No PCL here: PCD files are parsed by pcd_header.cpp / pcd_reader.cpp, which validate what
# PCL's reader trusts.
lidarpr_set_warnings(lidarpr_data)
add_library(lidarpr::data ALIAS lidarpr_data)
# Header-only part others include without linking data: dataset_config.h, sensor_model.h (preset names), scan.h, revisit_criteria.h.
lidarpr_headers(data DEPENDS lidarpr::core)
