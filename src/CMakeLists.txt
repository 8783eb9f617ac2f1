# One static library per module, in dependency order: each links only those above it
# (docs/architecture.md draws the graph); apps/ holds the executable.
add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(data)
add_subdirectory(sim)
add_subdirectory(projection)
add_subdirectory(model)
add_subdirectory(train)
add_subdirectory(eval)
add_subdirectory(describe)
add_subdirectory(recognition)
add_subdirectory(experiment)
add_subdirectory(apps)
