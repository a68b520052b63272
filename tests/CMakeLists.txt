find_package(GTest REQUIRED)
include(GoogleTest)

function(hydra_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

hydra_test(json_test cpp/json_test.cc)
target_link_libraries(json_test PRIVATE hydra_util)

add_subdirectory(cpp/control)
