# config: YAML files -> value tree (includes, overrides) -> module config structs.
# The only library that sees yaml-cpp.
add_library(lidarpr_config STATIC
  batch_grid.cpp
  experiment.cpp
  loader.cpp
  presets.cpp
  schema.cpp
  suggest.cpp
  value.cpp)
target_link_libraries(lidarpr_config PUBLIC lidarpr::core PRIVATE yaml-cpp)
lidarpr_set_warnings(lidarpr_config)
add_library(lidarpr::config ALIAS lidarpr_config)
