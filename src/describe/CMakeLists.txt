# describe: the place model over the projection-tensor cache as an eval::Describer, and
# descriptor banks of whole sequences (`lidarpr export`, `lidarpr eval` without --bank).
add_library(lidarpr_describe STATIC
  model_describer.cpp
  model_evaluation.cpp
  sequence_describer.cpp)
target_link_libraries(lidarpr_describe
  PUBLIC lidarpr::eval lidarpr::model lidarpr::projection lidarpr::data lidarpr::config)
lidarpr_set_warnings(lidarpr_describe)
add_library(lidarpr::describe ALIAS lidarpr_describe)
