add_subdirectory(lidarpr)
