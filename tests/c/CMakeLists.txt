# The C API tested from a C11 program, against the fixtures' PyTorch
# references (dump_reference writes them as flat files a C program can read).
add_executable(dump_reference dump_reference.cc)
target_link_libraries(dump_reference PRIVATE hydra_tools)
set(HYDRA_C_REFERENCES small_two_camera small_gmm)
list(TRANSFORM HYDRA_C_REFERENCES PREPEND ${HYDRA_FIXTURE_DIR}/)
add_test(NAME c_api_references COMMAND dump_reference ${HYDRA_C_REFERENCES})
set_tests_properties(c_api_references PROPERTIES FIXTURES_REQUIRED blobs FIXTURES_SETUP c_references)

add_executable(c_api_test c_api_test.c)
set_target_properties(c_api_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(c_api_test PRIVATE hydra_c m)
add_test(NAME c_api_test
         COMMAND c_api_test ${CMAKE_CURRENT_SOURCE_DIR}/wall_scene.json ${HYDRA_FIXTURE_DIR})
set_tests_properties(c_api_test PROPERTIES FIXTURES_REQUIRED "blobs;c_references")

add_executable(live_loop_c_test live_loop_test.c)
set_target_properties(live_loop_c_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
                                                  C_EXTENSIONS OFF)
target_link_libraries(live_loop_c_test PRIVATE hydra_c m)
add_test(NAME live_loop_c_test COMMAND live_loop_c_test ${HYDRA_FIXTURE_DIR})
set_tests_properties(live_loop_c_test PROPERTIES FIXTURES_REQUIRED blobs)
