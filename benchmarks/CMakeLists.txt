# Google Benchmark programs (LIDARPR_BUILD_BENCHMARKS=ON). Figures go to docs/benchmarks.md
# with the command that produced them.
find_package(benchmark REQUIRED)

function(lidarpr_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE LIDARPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  lidarpr_set_warnings(${name})
endfunction()

# Benchmarks, one program per module:
lidarpr_add_benchmark(model_bench model_bench.cpp LIBS lidarpr::model)
target_compile_definitions(model_bench PRIVATE LIDARPR_PYTHON="${LIDARPR_PYTHON_FOR_TOOLS}")
lidarpr_add_benchmark(heads_bench heads_bench.cpp LIBS lidarpr::model)
target_compile_definitions(heads_bench PRIVATE LIDARPR_PYTHON="${LIDARPR_PYTHON_FOR_TOOLS}")
lidarpr_add_benchmark(projection_bench projection_bench.cpp LIBS lidarpr::projection nanoflann::nanoflann)
lidarpr_add_benchmark(sim_bench sim_bench.cpp LIBS lidarpr::sim lidarpr_test_support)
lidarpr_add_benchmark(data_bench data_bench.cpp LIBS lidarpr::data)
if(LIDARPR_WITH_ROSBAG)
  lidarpr_add_benchmark(rosbag_bench rosbag_bench.cpp LIBS lidarpr::data)
endif()
lidarpr_add_benchmark(eval_bench eval_bench.cpp LIBS lidarpr::eval)
lidarpr_add_benchmark(train_bench train_bench.cpp LIBS lidarpr::train lidarpr_test_support)
lidarpr_add_benchmark(recognition_bench recognition_bench.cpp
  LIBS lidarpr::recognition lidarpr::model lidarpr_test_support)
target_compile_definitions(recognition_bench PRIVATE LIDARPR_PYTHON="${LIDARPR_PYTHON_FOR_TOOLS}")
lidarpr_add_benchmark(map_bench map_bench.cpp LIBS lidarpr::recognition)
lidarpr_add_benchmark(scancontext_bench scancontext_bench.cpp
  LIBS lidarpr::scancontext lidarpr_test_support faiss)
if(LIDARPR_WITH_CERES)
  lidarpr_add_benchmark(posegraph_bench posegraph_bench.cpp LIBS lidarpr::posegraph lidarpr::eval)
endif()
lidarpr_add_benchmark(verification_bench verification_bench.cpp
  LIBS lidarpr::recognition lidarpr::scancontext lidarpr_test_support)
