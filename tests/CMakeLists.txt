find_package(GTest REQUIRED)
include(GoogleTest)
# The fixture exporter and the Python parity tests run on Python3_EXECUTABLE
# (/usr/bin/python3 unless configured otherwise: CMakeLists.txt).
find_package(Python3 COMPONENTS Interpreter REQUIRED)

function(hydra_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

hydra_test(json_test cpp/json_test.cc)
target_link_libraries(json_test PRIVATE hydra_util)
hydra_test(crc32_test cpp/crc32_test.cc)
target_link_libraries(crc32_test PRIVATE hydra_util)
hydra_test(npz_test cpp/npz_test.cc)
target_link_libraries(npz_test PRIVATE hydra_io)

# Seeded random blobs + PyTorch references for the C++ tests (needs python3-torch).
set(HYDRA_FIXTURE_DIR ${PROJECT_BINARY_DIR}/fixtures)
add_test(NAME export_fixtures
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_fixtures.py ${HYDRA_FIXTURE_DIR})
set_tests_properties(export_fixtures PROPERTIES FIXTURES_SETUP blobs TIMEOUT 600)

function(hydra_fixture_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main hydra_tools)
  target_compile_definitions(${name} PRIVATE HYDRA_FIXTURE_DIR="${HYDRA_FIXTURE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES FIXTURES_REQUIRED blobs)
endfunction()

# Every kernel test runs once per CPU level of the architecture (a test
# parameter; the levels this CPU lacks are skipped, saying so).
hydra_test(kernels_test cpp/kernels_test.cc cpp/conv_winograd_test.cc cpp/bfdot_test.cc
           cpp/conv_int16_test.cc)
target_link_libraries(kernels_test PRIVATE hydra_rt_internal)
if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  # The emulated CPU (qemu -cpu max) must be detected at the armv86 level.
  gtest_discover_tests(kernels_test TEST_SUFFIX ".expect_armv86" DISCOVERY_TIMEOUT 60
                       TEST_FILTER "CpuLevel.DetectsTheExpectedLevel"
                       PROPERTIES ENVIRONMENT "HYDRA_EXPECT_CPU=armv86")
endif()
hydra_test(accuracy_table_test cpp/accuracy_table_test.cc)
target_link_libraries(accuracy_table_test PRIVATE hydra_tools)
hydra_test(tensor_names_test cpp/tensor_names_test.cc)
target_link_libraries(tensor_names_test PRIVATE hydra_rt_internal)
hydra_test(arena_test cpp/arena_test.cc)
target_link_libraries(arena_test PRIVATE hydra_rt_internal)
hydra_fixture_test(blob_test cpp/blob_test.cc)
hydra_fixture_test(reference_test cpp/reference_test.cc)
hydra_fixture_test(corruption_sweep_test cpp/corruption_sweep_test.cc)
target_link_libraries(corruption_sweep_test PRIVATE hydra_control_internal)
hydra_fixture_test(policy_test cpp/policy_test.cc)
target_link_libraries(policy_test PRIVATE hydra_alloc_counter)
hydra_fixture_test(policy_metadata_test cpp/policy_metadata_test.cc)
hydra_fixture_test(frame_encoding_test cpp/frame_encoding_test.cc)
hydra_fixture_test(live_loop_test cpp/live_loop_test.cc)
target_link_libraries(live_loop_test PRIVATE hydra_control_internal hydra_alloc_counter)

add_subdirectory(cpp/control)
add_subdirectory(c)
hydra_test(worker_pool_test cpp/worker_pool_test.cc)
target_link_libraries(worker_pool_test PRIVATE hydra_rt_internal)
if(HYDRA_BUILD_SIM)
  hydra_test(sim_test cpp/sim/sim_test.cc)
  target_link_libraries(sim_test PRIVATE hydra_sim)
  hydra_test(eval_summary_test cpp/sim/eval_summary_test.cc)
  target_link_libraries(eval_summary_test PRIVATE hydra_sim)
endif()
