# python: the `lidarpr` Python package, a pybind11 module (_lidarpr) over the libraries
# data, projection, eval, scancontext and config, plus the pure-Python part in lidarpr/.
# The build tree's package is build/python/lidarpr: `PYTHONPATH=build/python python3`.

# The interpreter with numpy and torch (LIDARPR_PYTHON_FOR_TOOLS, Debian's /usr/bin/python3);
# another python3 first on PATH (pyenv, conda) would build a module it cannot import.
if(NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE "${LIDARPR_PYTHON_FOR_TOOLS}")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "lidarpr: pybind11 not found, the Python package is not built (install "
                 "pybind11-dev and python3-dev, or turn LIDARPR_BUILD_PYTHON off)")
  return()
endif()
message(STATUS "lidarpr: Python package for ${Python_EXECUTABLE} (${Python_VERSION})")

# The bindings call only the public surface (cmake/LidarprInstall.cmake): a binding that
# needs an internal header means the surface lacks something, so the build says so.
file(GLOB binding_sources "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/src/*.h")
if(NOT LIDARPR_WITH_CERES)  # not compiled, and its header is not installed
  list(FILTER binding_sources EXCLUDE REGEX "bind_posegraph\\.cpp$")
endif()
foreach(source IN LISTS binding_sources)
  file(STRINGS "${source}" includes REGEX "^#include \"[a-z_]+/")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" included "${line}")
    if(NOT included IN_LIST LIDARPR_INSTALLED_HEADERS)
      message(FATAL_ERROR "${source} includes ${included}, which is not a public header: add it "
                          "to LIDARPR_PUBLIC_HEADERS (cmake/LidarprInstall.cmake) or do without")
    endif()
  endforeach()
endforeach()

pybind11_add_module(_lidarpr MODULE
  src/arrays.cpp
  src/config_object.cpp
  src/error_translation.cpp
  src/bind_banks.cpp
  src/bind_ensembles.cpp
  src/bind_cache.cpp
  src/bind_errors_config.cpp
  src/bind_evaluation.cpp
  src/bind_projection.cpp
  src/bind_scan_context.cpp
  src/bind_scans.cpp
  src/bind_sequence.cpp
  src/module.cpp)
target_link_libraries(_lidarpr PRIVATE
  lidarpr::bank lidarpr::config lidarpr::data lidarpr::eval lidarpr::projection lidarpr::scancontext
  nlohmann_json::nlohmann_json)
if(LIDARPR_WITH_CERES)  # lidarpr.PoseGraph
  target_sources(_lidarpr PRIVATE src/bind_posegraph.cpp)
  target_link_libraries(_lidarpr PRIVATE lidarpr::posegraph)
endif()
lidarpr_set_warnings(_lidarpr)

# The online recognizer links the place model (LibTorch) and the recognizer of a config
# (recognizer_factory: recognition and config, not the experiment stages): a module
# of its own, imported on first use of lidarpr.PlaceRecognizer, so `import lidarpr` stays
# light (0.16 s against 0.6 s with LibTorch loaded).
pybind11_add_module(_online MODULE src/online_module.cpp src/arrays.cpp src/config_object.cpp
                    src/error_translation.cpp)
target_link_libraries(_online PRIVATE lidarpr::recognizer_factory lidarpr::config)
lidarpr_set_warnings(_online)

set(LIDARPR_PYTHON_PACKAGE_DIR "${CMAKE_BINARY_DIR}/python/lidarpr")
set_target_properties(_lidarpr _online PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                                   "${LIDARPR_PYTHON_PACKAGE_DIR}")
set(LIDARPR_PYTHON_SOURCES __init__.py __init__.pyi py.typed torch.py _cli.py _system_libraries.py)
foreach(file IN LISTS LIDARPR_PYTHON_SOURCES)
  configure_file("lidarpr/${file}" "${LIDARPR_PYTHON_PACKAGE_DIR}/${file}" COPYONLY)
endforeach()

# Debian's python3 reads <prefix>/lib/python3.X/dist-packages for prefix /usr/local.
set(LIDARPR_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the lidarpr package, relative to the prefix")
install(TARGETS _lidarpr _online LIBRARY DESTINATION "${LIDARPR_PYTHON_INSTALL_DIR}/lidarpr")
list(TRANSFORM LIDARPR_PYTHON_SOURCES PREPEND "lidarpr/")
install(FILES ${LIDARPR_PYTHON_SOURCES} DESTINATION "${LIDARPR_PYTHON_INSTALL_DIR}/lidarpr")
