if(NOT LIDARPR_DEPS_BUNDLE)  # a bundle brings GoogleTest's targets (cmake/LidarprBundle.cmake)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

# Shared test helpers (temporary folders, the ../shared sample locator, numpy cross-checks).
add_library(lidarpr_test_support STATIC support/test_support.cpp)
target_include_directories(lidarpr_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lidarpr_test_support PUBLIC lidarpr::core GTest::gtest)
target_compile_definitions(lidarpr_test_support PUBLIC
  LIDARPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LIDARPR_PYTHON="${LIDARPR_PYTHON_FOR_TOOLS}"
  LIDARPR_BINARY="$<TARGET_FILE:lidarpr>")
lidarpr_set_warnings(lidarpr_test_support)

# One test binary per module: lidarpr_add_test(<module> <sources...> LIBS <libs...>)
function(lidarpr_add_test module)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  set(target test_${module})
  add_executable(${target} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} lidarpr_test_support GTest::gtest_main)
  lidarpr_set_warnings(${target})
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module})
endfunction()

lidarpr_add_test(core
  core/atomic_file_test.cpp
  core/checksum_test.cpp
  core/csv_test.cpp
  core/error_test.cpp
  core/float_buffer_test.cpp
  core/npy_test.cpp
  core/progress_test.cpp
  core/rng_test.cpp
  core/threads_test.cpp
  core/run_directory_test.cpp
  core/checked_size_test.cpp
  core/crc32_test.cpp
  core/distribution_test.cpp
  core/npz_test.cpp
  core/file_lock_test.cpp
  core/serial_worker_test.cpp
  LIBS lidarpr::core GTest::gmock)

lidarpr_add_test(config
  config/loader_test.cpp
  config/schema_test.cpp
  config/experiment_test.cpp
  config/presets_test.cpp
  config/batch_grid_test.cpp
  LIBS lidarpr::config GTest::gmock)

# The model: a tiny DINOv3 is exported by scripts/export_dinov3.py at test time into
# LIDARPR_MODEL_TEST_DIR (cached by the script's checksum).
lidarpr_add_test(model
  model/model_fixture.cpp
  model/backbone_test.cpp
  model/export_test.cpp
  model/aggregation_heads_test.cpp
  model/heads_test.cpp
  model/lora_test.cpp
  model/model_config_test.cpp
  model/place_model_test.cpp
  model/reduced_precision_test.cpp
  model/torch_compat_test.cpp
  LIBS lidarpr::model lidarpr::config GTest::gmock)
target_compile_definitions(test_model PRIVATE LIDARPR_MODEL_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/model_fixtures")

lidarpr_add_test(sim
  sim/geometry_test.cpp
  sim/lidar_test.cpp
  sim/realism_test.cpp
  sim/roundtrip_test.cpp
  sim/sim_config_test.cpp
  sim/simulate_cli_test.cpp
  sim/simulator_test.cpp
  sim/surface_test.cpp
  sim/trajectory_test.cpp
  sim/world_test.cpp
  LIBS lidarpr::sim lidarpr::data lidarpr::projection lidarpr::config)

# The command-line front end, driven as a user would (exit codes, messages).
lidarpr_add_test(cli
  cli/cli_test.cpp
  cli/column_rerank_cli_test.cpp
  cli/dataset_stats_cli_test.cpp
  cli/distributed_test.cpp
  cli/ensemble_cli_test.cpp
  cli/experiments_test.cpp
  cli/loop_test.cpp
  cli/run_test.cpp
  cli/scan_context_cli_test.cpp
  model/model_fixture.cpp
  LIBS lidarpr::core lidarpr::config lidarpr::distributed lidarpr::bank nlohmann_json::nlohmann_json
       GTest::gmock)
add_dependencies(test_cli lidarpr)
# `lidarpr run` trains with the tiny backbone of the model tests (shared fixture folder).
target_include_directories(test_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_cli PRIVATE LIDARPR_MODEL_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/model_fixtures")

# ROS bags: recordings written by python3-rosbag and by independent writers from the
# specifications (tests/rosbag/*.py), carrying the real KITTI scans of ../shared.
if(LIDARPR_WITH_ROSBAG)
  lidarpr_add_test(rosbag
    rosbag/recording_fixture.cpp
    rosbag/kitti_expectation.cpp
    rosbag/message_walk.cpp
    rosbag/ros1_bag_test.cpp
    rosbag/mcap_test.cpp
    rosbag/db3_test.cpp
    rosbag/ros_messages_test.cpp
    rosbag/tf_buffer_test.cpp
    rosbag/rosbag_sequence_test.cpp
    rosbag/rosbag_cli_test.cpp
    LIBS lidarpr::rosbag lidarpr::data lidarpr::config GTest::gmock)
endif()

lidarpr_add_test(data
  data/dataset_config_test.cpp
  data/ground_truth_test.cpp
  data/poses_test.cpp
  data/scan_readers_test.cpp
  data/sequence_test.cpp
  data/shared_data_test.cpp
  LIBS lidarpr::data lidarpr::config GTest::gmock)
if(LIDARPR_WITH_PCL)
  # PCL writes the reference PCD files that lidarpr's own reader must read back.
  target_sources(test_data PRIVATE data/pcd_reader_test.cpp)
  target_link_libraries(test_data PRIVATE ${PCL_LIBRARIES})
  target_include_directories(test_data SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()

lidarpr_add_test(projection
  projection/cache_cli_test.cpp
  projection/cache_test.cpp
  projection/column_alignment_test.cpp
  projection/curvature_test.cpp
  projection/nearest_neighbours_test.cpp
  projection/preprocess_test.cpp
  projection/paper_orientation_test.cpp
  projection/projector_test.cpp
  projection/scan_statistics_test.cpp
  projection/schema_test.cpp
  LIBS lidarpr::projection lidarpr::data lidarpr::config GTest::gmock)
add_dependencies(test_projection lidarpr)

# The world of a data-parallel run and its launcher (the 2-process runs are in cli/).
lidarpr_add_test(distributed
  distributed/world_test.cpp
  LIBS lidarpr::distributed)

lidarpr_add_test(train
  train/tuples_test.cpp
  train/multi_similarity_test.cpp
  train/session_pool_test.cpp
  train/point_perturbation_test.cpp
  train/logs_test.cpp
  train/checkpoint_test.cpp
  train/gradient_buckets_test.cpp
  train/trainer_test.cpp
  train/pretrainer_test.cpp
  train/tensor_yaw_test.cpp
  train/train_cli_test.cpp
  train/pretrain_cli_test.cpp
  LIBS lidarpr::train)
add_dependencies(test_train lidarpr)
target_compile_definitions(test_train PRIVATE LIDARPR_TRAIN_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/train_models")

lidarpr_add_test(eval
  eval/bank_test.cpp
  eval/ensemble_test.cpp
  eval/batch_test.cpp
  eval/cli_eval_test.cpp
  eval/evaluate_test.cpp
  eval/metrics_test.cpp
  eval/rerank_test.cpp
  eval/retrieval_test.cpp
  eval/trajectory_error_test.cpp
  LIBS lidarpr::eval lidarpr::projection faiss ${OpenCV_LIBS} GTest::gmock)
target_include_directories(test_eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(LIDARPR_WITH_OPENCV)  # the plots are decoded again with OpenCV
  target_sources(test_eval PRIVATE eval/plot_test.cpp)
endif()
add_dependencies(test_eval lidarpr)

# The place model over the projection cache (module describe): a tiny simulated sequence
# and the tiny backbone of the model tests (shared fixture folder). The trainer's cache
# image source is tested here too, on the same simulated sequence.
lidarpr_add_test(describe
  describe/describe_fixture.cpp
  describe/describe_test.cpp
  describe/cli_describe_test.cpp
  describe/cache_source_test.cpp
  model/model_fixture.cpp
  LIBS lidarpr::describe lidarpr::train lidarpr::sim lidarpr::config GTest::gmock)
target_include_directories(test_describe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_describe PRIVATE LIDARPR_MODEL_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/model_fixtures")
add_dependencies(test_describe lidarpr)

# The Scan Context baseline against its definition, on the real KITTI scans.
lidarpr_add_test(scancontext
  scancontext/scan_context_test.cpp
  LIBS lidarpr::scancontext lidarpr::eval GTest::gmock)

# Online place recognition used as a SLAM system uses it: an in-memory simulated session
# and the tiny backbone of the model tests (shared fixture folder).
lidarpr_add_test(recognition
  recognition/accept_rule_test.cpp
  recognition/ensemble_describer_test.cpp
  recognition/map_validation_test.cpp
  recognition/odometry_drift_test.cpp
  recognition/place_map_search_test.cpp
  recognition/recognizer_test.cpp
  recognition/row_store_test.cpp
  recognition/relocalizer_test.cpp
  recognition/threshold_calibration_test.cpp
  recognition/verification_test.cpp
  model/model_fixture.cpp
  LIBS lidarpr::recognition lidarpr::scancontext lidarpr::sim faiss GTest::gmock)
target_include_directories(test_recognition PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_recognition PRIVATE LIDARPR_MODEL_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}/model_fixtures")

if(LIDARPR_WITH_CERES)
  lidarpr_add_test(posegraph
    posegraph/information_test.cpp
    posegraph/pose_graph_test.cpp
    LIBS lidarpr::posegraph GTest::gmock)
endif()

# The experiment library's rules (what `lidarpr run` reuses) and the replay engine of
# `lidarpr loop`, without the CLI.
lidarpr_add_test(experiment
  experiment/loop_replay_engine_test.cpp
  experiment/up_to_date_test.cpp
  LIBS lidarpr::experiment GTest::gmock)
if(LIDARPR_WITH_CERES)  # the replay's pose graph; without Ceres it refuses (tests/cli/loop_test.cpp)
  target_sources(test_experiment PRIVATE experiment/loop_graph_test.cpp)
endif()

# The quickstart (README's main command) in miniature: every stage end to end.
add_test(NAME Quickstart.Miniature
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/quickstart/quickstart_miniature.sh
                 $<TARGET_FILE:lidarpr> ${LIDARPR_PYTHON_FOR_TOOLS})
set_tests_properties(Quickstart.Miniature PROPERTIES LABELS quickstart TIMEOUT 900
                     SKIP_REGULAR_EXPRESSION "SKIPPED:")

if(LIDARPR_WITH_PCL)  # the PCD mutants are compressed with PCL's LZF, an independent encoder
  # The fuzz harness (tests/fuzz): every reader of untrusted files against mutants of valid
  # inputs and the committed regression corpus of hostile ones. ctest replays the corpus and
  # fuzzes each target for a few seconds; `lidarpr_fuzz --seconds 60` runs longer.
  add_executable(lidarpr_fuzz fuzz/fuzz_main.cpp fuzz/fuzz_targets.cpp fuzz/mutator.cpp)
  target_include_directories(lidarpr_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(lidarpr_fuzz SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(lidarpr_fuzz PRIVATE lidarpr::train lidarpr::eval lidarpr::recognition
                        lidarpr::config ${PCL_IO_LIBRARIES})
  target_compile_definitions(lidarpr_fuzz PRIVATE LIDARPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LIDARPR_FUZZ_RECORDINGS=$<BOOL:${LIDARPR_WITH_ROSBAG}>)  # the ROS bag readers' targets
  lidarpr_set_warnings(lidarpr_fuzz)
  add_test(NAME Fuzz.RegressionCorpus
           COMMAND lidarpr_fuzz --replay-only --findings ${CMAKE_CURRENT_BINARY_DIR}/fuzz-findings)
  add_test(NAME Fuzz.Mutation
           COMMAND lidarpr_fuzz --seconds 2 --findings ${CMAKE_CURRENT_BINARY_DIR}/fuzz-findings)
  set_tests_properties(Fuzz.RegressionCorpus Fuzz.Mutation PROPERTIES LABELS fuzz TIMEOUT 300)
endif()
# The installed package and the example a SLAM system would write against it.
add_test(NAME Install.ExampleBuildsAgainstTheInstalledPackage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_example.sh
                 ${PROJECT_BINARY_DIR} ${LIDARPR_PYTHON_FOR_TOOLS})
set_tests_properties(Install.ExampleBuildsAgainstTheInstalledPackage PROPERTIES
                     LABELS install TIMEOUT 900 SKIP_REGULAR_EXPRESSION "SKIPPED:")
# `pip install .` and `python3 -m build --wheel` (pyproject.toml, setup.py), each installed into
# a temporary virtual environment, with this build's targets (LIDARPR_CMAKE_BUILD_DIR).
add_test(NAME Install.PipAndWheel
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/pip_install.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${LIDARPR_PYTHON_FOR_TOOLS})
set_tests_properties(Install.PipAndWheel PROPERTIES
                     LABELS install TIMEOUT 1200 SKIP_REGULAR_EXPRESSION "SKIPPED:")

# The committed .clang-format is the code's style: every C++ file must follow it.
add_test(NAME Style.ClangFormat COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
set_tests_properties(Style.ClangFormat PROPERTIES LABELS style SKIP_RETURN_CODE 77)
# CMake states the layering: every cross-module include has a declared edge, none is unused,
# no cycle; docs/architecture.md has a table row for every module, and its diagram and edge
# list are the build's (scripts/check_layering.py).
add_test(NAME Style.Layering
         COMMAND ${LIDARPR_PYTHON_FOR_TOOLS} ${PROJECT_SOURCE_DIR}/scripts/check_layering.py)
set_tests_properties(Style.Layering PROPERTIES LABELS style)

# The GPU check of scripts/device_check.sh (issue 18): its descriptor benchmark, and the whole
# script at toy sizes on the CPU against this build (the tests it would run are run above).
add_executable(lidarpr_device_bench ${PROJECT_SOURCE_DIR}/benchmarks/device_bench.cpp)
target_link_libraries(lidarpr_device_bench PRIVATE lidarpr::model lidarpr::core CLI11::CLI11
                      nlohmann_json::nlohmann_json)
lidarpr_set_warnings(lidarpr_device_bench)
add_test(NAME DeviceCheck.ReducedOnCpu
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/device/device_check_reduced.sh
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${LIDARPR_PYTHON_FOR_TOOLS})
set_tests_properties(DeviceCheck.ReducedOnCpu PROPERTIES LABELS device TIMEOUT 600
                     SKIP_REGULAR_EXPRESSION "SKIPPED:")
add_dependencies(lidarpr_device_bench lidarpr)

# The Python package's tests (pytest, tests/python), one ctest entry per file, run by the
# interpreter the package is built for, against the build tree's package and CLI.
if(TARGET _lidarpr)
  file(GLOB LIDARPR_PYTHON_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py")
  foreach(test_file IN LISTS LIDARPR_PYTHON_TESTS)
    get_filename_component(test_name "${test_file}" NAME_WE)
    add_test(NAME Python.${test_name}
             COMMAND "${LIDARPR_PYTHON_FOR_TOOLS}" -m pytest -q -p no:cacheprovider "${test_file}")
    set_tests_properties(Python.${test_name} PROPERTIES
      LABELS python
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;LIDARPR_BINARY=$<TARGET_FILE:lidarpr>;LIDARPR_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  # The hand-written stubs (python/lidarpr/__init__.pyi) against the built modules: mypy's
  # stubtest fails on a name one has and the other lacks, check_stub_signatures.py on
  # parameters that differ from pybind11's signature lines (skipped without python3-mypy).
  add_test(NAME Python.Stubs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/check_stubs.sh
                   "${LIDARPR_PYTHON_FOR_TOOLS}" ${CMAKE_BINARY_DIR} $<IF:$<BOOL:${LIDARPR_WITH_CERES}>,ON,OFF>)
  set_tests_properties(Python.Stubs PROPERTIES LABELS python TIMEOUT 300
                       SKIP_REGULAR_EXPRESSION "SKIPPED:")
else()
  # Without pybind11 the package is not built: a skip for a user, a failure under CI=true.
  add_test(NAME Python.PackageBuilt
           COMMAND sh -c "echo 'the lidarpr Python package was not built (pybind11 not found)'; [ \"$CI\" != true ] && [ \"$CI\" != 1 ] && exit 77; exit 1")
  set_tests_properties(Python.PackageBuilt PROPERTIES LABELS python SKIP_RETURN_CODE 77)
endif()
