# Control benchmark: RunControlBench() for `hydra-rt bench`, and control_bench.
add_library(hydra_control_bench STATIC control_bench.cc)
target_include_directories(hydra_control_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hydra_control_bench PUBLIC hydra_control PRIVATE Eigen3::Eigen)

add_executable(control_bench control_bench_main.cc)
target_link_libraries(control_bench PRIVATE hydra_control_bench)
