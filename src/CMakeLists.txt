# One static library per module, in dependency order: each links only those above it
# (docs/architecture.md draws the graph); apps/ holds the executable.
add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(rosbag)  # the library only with LIDARPR_WITH_ROSBAG
add_subdirectory(data)
add_subdirectory(scancontext)
add_subdirectory(sim)
add_subdirectory(projection)
add_subdirectory(distributed)
add_subdirectory(model)
add_subdirectory(train)
add_subdirectory(bank)
add_subdirectory(eval)
add_subdirectory(describe)
add_subdirectory(recognition)
add_subdirectory(recognizer_factory)
add_subdirectory(posegraph)  # the library only with LIDARPR_WITH_CERES
add_subdirectory(experiment)
add_subdirectory(apps)
