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
