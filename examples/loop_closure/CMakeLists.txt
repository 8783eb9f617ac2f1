# A SLAM system's view of lidarpr: the installed package, one program.
#   cmake -S examples/loop_closure -B build-example -DCMAKE_PREFIX_PATH=<lidarpr install prefix>
#   cmake --build build-example
cmake_minimum_required(VERSION 3.18)
# C as well as CXX: PCL's VTK config, pulled in by lidarpr's, references MPI::MPI_C.
project(lidarpr_loop_closure_example C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(lidarpr 0.1 REQUIRED)
add_executable(loop_closure main.cpp)
# What a robot links (stated in lidarpr's cmake/LidarprInstall.cmake): recognizer_factory, for
# the --config mode, which brings recognition and config; a program that builds its recognizer
# in code only links lidarpr::recognition. lidarpr::lidarpr would bring every module.
target_link_libraries(loop_closure PRIVATE lidarpr::recognizer_factory)
