# Tests of the control library (test-time execution).
function(hydra_control_test name)
  hydra_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hydra_control_internal Eigen3::Eigen)
endfunction()

# Reads controller cases on stdin for the Python twin's parity test.
add_executable(waypoint_controller_cases waypoint_controller_cases.cc)
target_link_libraries(waypoint_controller_cases PRIVATE hydra_control_internal)
add_test(NAME waypoint_controller_parity
  COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
          ${PROJECT_SOURCE_DIR}/tests/python/test_waypoint_controller_parity.py)
string(JOIN " " hydra_emulator ${CMAKE_CROSSCOMPILING_EMULATOR})
set_tests_properties(waypoint_controller_parity PROPERTIES
  ENVIRONMENT "HYDRA_BUILD_DIR=${PROJECT_BINARY_DIR};HYDRA_EMULATOR=${hydra_emulator}" TIMEOUT 300)

hydra_control_test(quaternion_test quaternion_test.cc)
hydra_control_test(waypoint_controller_test waypoint_controller_test.cc)
hydra_control_test(convex_hull_test convex_hull_test.cc)
hydra_control_test(scene_loader_test scene_loader_test.cc)
hydra_control_test(segment_checker_test segment_checker_test.cc)
hydra_control_test(mode_rule_test mode_rule_test.cc)
hydra_control_test(mode_machine_test mode_machine_test.cc)
hydra_control_test(mode_machine_script_test mode_machine_script_test.cc)
hydra_control_test(segment_command_test segment_command_test.cc)
target_link_libraries(segment_command_test PRIVATE hydra_segment_command)
hydra_control_test(control_clock_test control_clock_test.cc)
