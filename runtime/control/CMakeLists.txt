# hydra_control: test-time execution (mode machine, waypoint controller,
# FCL segment checker, scene loading).
find_package(fcl REQUIRED)  # CMake package, not fcl.pc (which forces -std=c++11)

add_library(hydra_control STATIC
  control_clock.cc
  convex_hull.cc
  fcl_geometry.cc
  mode_machine.cc
  mode_rule.cc
  pose.cc
  quaternion.cc
  scene_loader.cc
  scene_validate.cc
  segment_checker.cc
  waypoint_controller.cc
)
target_link_libraries(hydra_control PUBLIC hydra_util PRIVATE Eigen3::Eigen fcl)

# The `hydra-rt segment` subcommand, linked into the hydra-rt tool.
add_library(hydra_segment_command STATIC ${PROJECT_SOURCE_DIR}/runtime/tools/segment_command.cc)
target_link_libraries(hydra_segment_command PUBLIC hydra_control)
target_link_libraries(hydra-rt PRIVATE hydra_segment_command)

# bench/ is not added by the top-level CMakeLists; it holds the control benchmark.
add_subdirectory(${PROJECT_SOURCE_DIR}/bench ${PROJECT_BINARY_DIR}/bench)
