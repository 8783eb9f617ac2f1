# sim: procedural worlds, trajectories, LiDAR ray casting and dataset writers.
add_library(lidarpr_sim STATIC
  dataset_writer.cpp
  geometry.cpp
  lidar.cpp
  path.cpp
  simulator.cpp
  surface.cpp
  terrain.cpp
  trajectory.cpp
  world.cpp
  world_builder.cpp
  world_changes.cpp)
target_link_libraries(lidarpr_sim PUBLIC lidarpr::data lidarpr::core Eigen3::Eigen Threads::Threads
  PRIVATE ${OpenCV_LIBS})
target_include_directories(lidarpr_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
lidarpr_set_warnings(lidarpr_sim)
lidarpr_source_if(lidarpr_sim LIDARPR_WITH_OPENCV preview.cpp preview_without_opencv.cpp)

# PCL stays in one small target so its flags do not reach the rest of the module.
if(LIDARPR_WITH_PCL)
  add_library(lidarpr_sim_pcd STATIC pcd_writer.cpp)
  target_include_directories(lidarpr_sim_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(lidarpr_sim_pcd PRIVATE lidarpr::core lidarpr::data Eigen3::Eigen
    ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES})
else()
  add_library(lidarpr_sim_pcd STATIC pcd_writer_without_pcl.cpp)
  target_link_libraries(lidarpr_sim_pcd PRIVATE lidarpr::core lidarpr::data Eigen3::Eigen)
endif()
lidarpr_set_warnings(lidarpr_sim_pcd)
target_link_libraries(lidarpr_sim PUBLIC lidarpr_sim_pcd)
add_library(lidarpr::sim ALIAS lidarpr_sim)
# Header-only part others include without linking sim: sim_config.h.
lidarpr_headers(sim DEPENDS lidarpr::data_headers lidarpr::core)
