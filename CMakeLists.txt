cmake_minimum_required(VERSION 3.18)
# The version lives in include/hydra/version.h (the macros and hydra_version()).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/hydra/version.h _hydra_version_line
     REGEX "^#define HYDRA_VERSION_STRING ")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" _hydra_version "${_hydra_version_line}")
project(hydra_rt VERSION ${_hydra_version} LANGUAGES C CXX)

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
# sim/: MuJoCo tasks and demonstrations (`hydra-rt sim`), when libmujoco-dev is installed.
find_package(mujoco QUIET)
option(HYDRA_BUILD_SIM "Build sim/ (MuJoCo tasks, scripted expert, hydra-rt sim)" ${mujoco_FOUND})
if(HYDRA_BUILD_SIM AND NOT mujoco_FOUND)
  find_package(mujoco REQUIRED)
elseif(HYDRA_BUILD_SIM)
  # Debian's package lists /usr/include/libqhull_r/ (from libqhull-dev, not a
  # dependency); keep only the include directories that exist.
  get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mujoco_kept)
  foreach(_dir IN LISTS _mujoco_includes)
    if(EXISTS "${_dir}")
      list(APPEND _mujoco_kept "${_dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_kept}")
else()
  message(STATUS "sim/ not built (HYDRA_BUILD_SIM=OFF; needs libmujoco-dev)")
endif()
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
# The Python of the module (python/), the fixture exporter and the Python tests
# (tests/): Debian's interpreter, the one with numpy and torch (a pyenv
# python3 earlier on PATH is not it), unless -DPython3_EXECUTABLE names another.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter (numpy, torch)")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(Threads REQUIRED)
# Here, not in runtime/control: the static hydra_control's link to the fcl
# target must resolve wherever it is linked (else it is a bare -lfcl, which a
# cross build cannot find). CMake package, not fcl.pc (which forces -std=c++11).
find_package(fcl REQUIRED)

if(HYDRA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(runtime)
add_subdirectory(runtime/c_api)
if(HYDRA_BUILD_SIM)
  add_subdirectory(sim)
endif()
add_subdirectory(app)
add_subdirectory(python)
include(cmake/hydra_install.cmake)
include(cmake/hydra_package.cmake)
if(HYDRA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HYDRA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
