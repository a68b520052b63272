# hydra_rt_ros: a ROS 1 node on hydra::LiveLoop (ros/README.md).
#
# A plain CMake project against an installed (or built) hydra-rt and Debian
# 12's roscpp: Debian's libroscpp-dev ships roscpp.pc (pkg-config) but no
# roscppConfig.cmake, so roscpp comes from pkg-config here; the message
# packages are headers only. Inside a catkin workspace (catkin_make sets
# CATKIN_DEVEL_PREFIX) it also declares itself with catkin_package() and
# installs into the package's bin directory, so `rosrun hydra_rt_ros
# hydra_rt_node` finds it.
#   cmake -S ros -B build-ros -DCMAKE_PREFIX_PATH=<hydra-rt install prefix>
#   cmake --build build-ros
cmake_minimum_required(VERSION 3.18)
project(hydra_rt_ros LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(hydra_rt 0.1 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ROSCPP REQUIRED IMPORTED_TARGET roscpp)
foreach(header sensor_msgs/Image.h sensor_msgs/JointState.h geometry_msgs/PoseStamped.h
               geometry_msgs/TwistStamped.h diagnostic_msgs/DiagnosticArray.h)
  string(MAKE_C_IDENTIFIER "HYDRA_ROS_${header}" var)
  find_path(${var} ${header} HINTS ${ROSCPP_INCLUDE_DIRS})
  if(NOT ${var})
    message(FATAL_ERROR "${header} not found: apt-get install libsensor-msgs-dev "
                        "libgeometry-msgs-dev libdiagnostic-msgs-dev")
  endif()
endforeach()

if(DEFINED CATKIN_DEVEL_PREFIX)
  find_package(catkin REQUIRED)
  catkin_package()
endif()

# Message <-> hydra conversions: no ROS headers (a ROS 2 node reuses them).
add_library(hydra_ros_convert STATIC src/convert.cc)
target_include_directories(hydra_ros_convert PUBLIC src)
target_link_libraries(hydra_ros_convert PUBLIC hydra::rt hydra::control)

add_executable(hydra_rt_node src/node.cc)
target_link_libraries(hydra_rt_node PRIVATE hydra_ros_convert PkgConfig::ROSCPP)

# convert.cc's own test (no ROS master needed); scripts/ros_test.sh runs it.
enable_testing()
add_executable(convert_test test/convert_test.cc)
target_link_libraries(convert_test PRIVATE hydra_ros_convert)
add_test(NAME convert_test COMMAND convert_test)

if(DEFINED CATKIN_PACKAGE_BIN_DESTINATION)
  install(TARGETS hydra_rt_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(PROGRAMS test/replay.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  install(TARGETS hydra_rt_node RUNTIME DESTINATION bin)
endif()
