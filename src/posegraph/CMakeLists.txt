# posegraph: the SE(3) pose graph of loop closure (odometry and loop edges, a robust loss on
# the loops), solved with Ceres, which stays inside pose_graph.cpp, and the information of
# the edges a replay feeds it. The library is built only with LIDARPR_WITH_CERES; its
# settings (pose_graph_config.h) are header-only and always there, so a config names them
# in any build. It may include core and data.
lidarpr_headers(posegraph DEPENDS lidarpr::core)
if(LIDARPR_WITH_CERES)
  add_library(lidarpr_posegraph STATIC information.cpp pose_graph.cpp)
  target_link_libraries(lidarpr_posegraph
    PUBLIC lidarpr::posegraph_headers lidarpr::core Eigen3::Eigen
    PRIVATE lidarpr::data Ceres::ceres)
  lidarpr_set_warnings(lidarpr_posegraph)
  add_library(lidarpr::posegraph ALIAS lidarpr_posegraph)
endif()
