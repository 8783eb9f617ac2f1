# experiment: an experiment's stages (cache build/verify, train, export, eval) as functions,
# the rules that tell when a stage is up to date, run folders, run_experiment (what
# `lidarpr run` does), and online recognition built from a config and replayed over a
# sequence (`lidarpr loop`). The CLI only parses and calls these; a script or a test can too.
# May include every module below it; nothing but apps/ includes it.
add_library(lidarpr_experiment STATIC
  dataset_stats.cpp
  false_closures.cpp
  loop_calibration.cpp
  loop_replay.cpp
  loop_replay_engine.cpp
  loop_run_files.cpp
  run.cpp
  run_folder.cpp
  pretrain.cpp
  stages.cpp
  ensemble_export.cpp
  training_data.cpp
  up_to_date.cpp)
lidarpr_source_if(lidarpr_experiment LIDARPR_WITH_CERES loop_graph.cpp loop_graph_without_ceres.cpp)
if(LIDARPR_WITH_CERES)
  target_link_libraries(lidarpr_experiment PUBLIC lidarpr::posegraph)
endif()
target_link_libraries(lidarpr_experiment
  PUBLIC lidarpr::recognizer_factory lidarpr::recognition lidarpr::bank lidarpr::describe lidarpr::eval lidarpr::train lidarpr::model lidarpr::projection lidarpr::sim
         lidarpr::distributed lidarpr::data lidarpr::config lidarpr::posegraph_headers lidarpr::core
  PRIVATE nlohmann_json::nlohmann_json)
lidarpr_set_warnings(lidarpr_experiment)
add_library(lidarpr::experiment ALIAS lidarpr_experiment)
