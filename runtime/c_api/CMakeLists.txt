# hydra_c: the C API (include/hydra/c_api.h) over the policy runtime and control.
add_library(hydra_c c_api.cc)
target_include_directories(hydra_c PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(hydra_c PRIVATE hydra_rt hydra_control)
