# One static library per module. Dependencies point downward only:
#   core  <-  config  <-  apps/lidarpr
# (later modules: data, sim, projection, model, train, eval sit between core and apps).
add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(data)
add_subdirectory(apps)
