cmake_minimum_required(VERSION 3.18)
project(hydra_rt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HYDRA_WERROR "Treat warnings as errors" ON)
option(HYDRA_BUILD_TESTS "Build the ctest suite" ON)
option(HYDRA_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(HYDRA_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; scripts/fuzz.sh)" OFF)
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
if(HYDRA_WERROR)
  add_compile_options(-Werror)
endif()
# Round a*b+c alike on every target: x86-64's baseline has no FMA, but GCC
# would fuse it on aarch64, and near-ambiguous cases (a half turn in the
# waypoint controller) then part from the Python twin. The fast kernels opt
# back in (runtime/CMakeLists.txt).
add_compile_options(-ffp-contract=off)
if(HYDRA_FUZZ)
  # Every library instrumented for coverage, ASan and UBSan; the fuzzers link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Threads REQUIRED)

if(HYDRA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(runtime)
add_subdirectory(runtime/c_api)
add_subdirectory(python)
include(cmake/hydra_install.cmake)
if(HYDRA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HYDRA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
