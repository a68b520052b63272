# hydra_control: test-time execution (mode machine, waypoint controller,
# FCL segment checker, scene loading) and the live loop over a policy.

add_library(hydra_control_objects OBJECT
  control_clock.cc
  convex_hull.cc
  fcl_geometry.cc
  live_loop.cc
  mode_machine.cc
  mode_rule.cc
  pose.cc
  quaternion.cc
  scene_loader.cc
  scene_validate.cc
  segment_checker.cc
  waypoint_controller.cc
)
target_include_directories(hydra_control_objects PUBLIC ${PROJECT_SOURCE_DIR}/include
                                                 ${PROJECT_SOURCE_DIR}/runtime)
target_link_libraries(hydra_control_objects PRIVATE Eigen3::Eigen fcl)
add_library(hydra_control_internal STATIC)
target_link_libraries(hydra_control_internal PUBLIC hydra_control_objects hydra_rt_internal hydra_util
                                             PRIVATE fcl)
