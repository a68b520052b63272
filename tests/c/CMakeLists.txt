# The C API tested from a C11 program.
add_executable(c_api_test c_api_test.c)
set_target_properties(c_api_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(c_api_test PRIVATE hydra_c m)
add_test(NAME c_api_test COMMAND c_api_test ${CMAKE_CURRENT_SOURCE_DIR}/wall_scene.json)
