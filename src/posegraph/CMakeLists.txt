# posegraph: the SE(3) pose graph of loop closure (odometry and loop edges, a robust loss on
# the loops), solved with Ceres, which stays inside pose_graph.cpp. Built only with
# LIDARPR_WITH_CERES (src/CMakeLists.txt); it may include core and data.
add_library(lidarpr_posegraph STATIC pose_graph.cpp)
target_link_libraries(lidarpr_posegraph
  PUBLIC lidarpr::core Eigen3::Eigen
  PRIVATE lidarpr::data Ceres::ceres)
lidarpr_set_warnings(lidarpr_posegraph)
add_library(lidarpr::posegraph ALIAS lidarpr_posegraph)
