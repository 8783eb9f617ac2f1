# recognizer_factory: the recognizer a lidarpr config describes (describer, policy, index,
# the calibrated threshold file). Links recognition and config only: Python's _online, the
# `lidarpr loop` replay and a robot that keeps its settings in lidarpr's YAML use it without
# the trainer, the simulator or the experiment stages.
add_library(lidarpr_recognizer_factory STATIC recognizer_factory.cpp)
target_link_libraries(lidarpr_recognizer_factory
  PUBLIC lidarpr::recognition lidarpr::bank lidarpr::data lidarpr::core
  PRIVATE lidarpr::config lidarpr::projection nlohmann_json::nlohmann_json)
lidarpr_set_warnings(lidarpr_recognizer_factory)
add_library(lidarpr::recognizer_factory ALIAS lidarpr_recognizer_factory)
