# rosbag: a robot's recordings (ROS 1 bag 2.0, MCAP, ROS 2 sqlite3 bags) as topics and
# messages, and the messages a LiDAR dataset needs (PointCloud2, odometry, poses, TF)
# decoded from both serialisations (ROS 1, CDR). Links core only; data's rosbag sequence
# is its user. Built only with LIDARPR_WITH_ROSBAG.
if(LIDARPR_WITH_ROSBAG)
  add_library(lidarpr_rosbag STATIC
    decompress.cpp
    mcap_file.cpp
    mcap_records.cpp
    message_reader.cpp
    open_recording.cpp
    recording.cpp
    ros1_bag.cpp
    ros2_db3.cpp
    ros2_folder.cpp
    ros_messages.cpp
    tf_buffer.cpp)
  target_link_libraries(lidarpr_rosbag
    PUBLIC lidarpr::core Eigen3::Eigen
    PRIVATE BZip2::BZip2 SQLite::SQLite3 lidarpr_lz4 lidarpr_zstd)
  lidarpr_set_warnings(lidarpr_rosbag)
  add_library(lidarpr::rosbag ALIAS lidarpr_rosbag)
endif()
