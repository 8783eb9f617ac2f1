# The dependencies of lidarpr from a bundle made by scripts/device_bundle.sh, for a machine
# that has a compiler, CMake and a LibTorch but none of Debian's packages (a GPU machine
# reached for minutes at a time). The bundle holds Debian 12's headers and static
# libraries; every target below has the name its own CMake config gives it, so the modules'
# CMakeLists do not know where a dependency came from.

set(_bundle "${LIDARPR_DEPS_BUNDLE}")
if(NOT EXISTS "${_bundle}/include" OR NOT EXISTS "${_bundle}/lib" OR NOT EXISTS "${_bundle}/MANIFEST.txt")
  message(FATAL_ERROR "LIDARPR_DEPS_BUNDLE=${_bundle} is not a bundle of scripts/device_bundle.sh "
                      "(expected include/, lib/ and MANIFEST.txt there)")
endif()
message(STATUS "lidarpr: dependencies from the bundle ${_bundle}")

function(lidarpr_bundle_static target archive)
  set(path "${_bundle}/lib/${archive}")
  if(NOT EXISTS "${path}")
    message(FATAL_ERROR "The dependency bundle ${_bundle} has no lib/${archive}: remake it with scripts/device_bundle.sh")
  endif()
  add_library(${target} STATIC IMPORTED GLOBAL)
  set_target_properties(${target} PROPERTIES IMPORTED_LOCATION "${path}")
  target_include_directories(${target} SYSTEM INTERFACE "${_bundle}/include")
endfunction()

function(lidarpr_bundle_headers target)
  add_library(${target} INTERFACE IMPORTED GLOBAL)
  target_include_directories(${target} SYSTEM INTERFACE "${_bundle}/include" ${ARGN})
endfunction()

# fmt and spdlog as header-only libraries (Debian ships no static archive of either);
# Debian's spdlog is configured for an external fmt (its tweakme.h).
lidarpr_bundle_headers(fmt::fmt)
target_compile_definitions(fmt::fmt INTERFACE FMT_HEADER_ONLY=1)
lidarpr_bundle_headers(spdlog::spdlog)
target_compile_definitions(spdlog::spdlog INTERFACE SPDLOG_HEADER_ONLY SPDLOG_FMT_EXTERNAL)
target_link_libraries(spdlog::spdlog INTERFACE fmt::fmt)

lidarpr_bundle_headers(CLI11::CLI11)
lidarpr_bundle_headers(nlohmann_json::nlohmann_json)
lidarpr_bundle_headers(Eigen3::Eigen "${_bundle}/include/eigen3")
lidarpr_bundle_headers(nanoflann::nanoflann)

lidarpr_bundle_static(yaml-cpp libyaml-cpp.a)
lidarpr_bundle_static(lidarpr_xxhash libxxhash.a)

# faiss with the reference BLAS and LAPACK (Fortran, hence libgfortran and libquadmath):
# slow next to OpenBLAS, but IndexFlatL2 over a test's few hundred descriptors needs no more.
lidarpr_bundle_static(lidarpr_bundle_lapack liblapack.a)
lidarpr_bundle_static(lidarpr_bundle_blas libblas.a)
lidarpr_bundle_static(lidarpr_bundle_gfortran libgfortran.a)
lidarpr_bundle_static(lidarpr_bundle_quadmath libquadmath.a)
lidarpr_bundle_static(faiss libfaiss.a)
target_link_libraries(faiss INTERFACE lidarpr_bundle_lapack lidarpr_bundle_blas
                      lidarpr_bundle_gfortran lidarpr_bundle_quadmath OpenMP::OpenMP_CXX)
# Keep the reference BLAS to faiss: without this, the executable exports its sgemm_ and
# LibTorch's own GEMM calls bind to it instead of the optimised BLAS LibTorch was built with
# (the trainer's step was 5x slower on a CPU build).
target_link_options(faiss INTERFACE
                    "LINKER:--exclude-libs,libblas.a:liblapack.a:libgfortran.a:libquadmath.a")

# GoogleTest for tests/ (the names find_package(GTest) gives).
lidarpr_bundle_static(GTest::gtest libgtest.a)
target_link_libraries(GTest::gtest INTERFACE Threads::Threads)
lidarpr_bundle_static(GTest::gtest_main libgtest_main.a)
target_link_libraries(GTest::gtest_main INTERFACE GTest::gtest)
lidarpr_bundle_static(GTest::gmock libgmock.a)
target_link_libraries(GTest::gmock INTERFACE GTest::gtest)
set(GTest_FOUND TRUE)
