# Control benchmark: RunControlBench() for `hydra-rt bench`, and control_bench.
add_library(hydra_control_bench STATIC control_bench.cc)
target_include_directories(hydra_control_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hydra_control_bench PUBLIC hydra_control PRIVATE Eigen3::Eigen)

add_executable(control_bench control_bench_main.cc)
target_link_libraries(control_bench PRIVATE hydra_control_bench)

# Kernel benchmark: the encoder's conv shapes, fp32 and int8 (Google Benchmark;
# scripts/install_deps.sh installs it; the aarch64 sysroot has none, and
# nothing runs benchmarks under emulation).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(conv_kernels_bench conv_kernels_bench.cc)
  target_include_directories(conv_kernels_bench PRIVATE ${PROJECT_SOURCE_DIR}/runtime)
  target_link_libraries(conv_kernels_bench PRIVATE hydra_rt benchmark::benchmark)
else()
  message(STATUS "Google Benchmark not found: conv_kernels_bench is not built")
endif()
