# Control benchmark (app/control_bench.h, shared with `hydra-rt bench --control`).
add_executable(control_bench control_bench_main.cc)
target_link_libraries(control_bench PRIVATE hydra_control_bench)

# Kernel benchmark: the encoder's conv shapes, fp32 and int8 (Google Benchmark;
# scripts/install_deps.sh installs it; the aarch64 sysroot has none, and
# nothing runs benchmarks under emulation).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(conv_kernels_bench conv_kernels_bench.cc)
  target_include_directories(conv_kernels_bench PRIVATE ${PROJECT_SOURCE_DIR}/runtime)
  target_link_libraries(conv_kernels_bench PRIVATE hydra_rt_internal benchmark::benchmark)
else()
  message(STATUS "Google Benchmark not found: conv_kernels_bench is not built")
endif()

# Kernel peers: oneDNN and XNNPACK (Debian's libdnnl-dev, libxnnpack-dev,
# libpthreadpool-dev) beside the direct conv on the same shapes.
find_path(DNNL_INCLUDE dnnl.hpp)
find_library(DNNL_LIB dnnl)
find_path(XNNPACK_INCLUDE xnnpack.h)
find_library(XNNPACK_LIB XNNPACK)
find_library(PTHREADPOOL_LIB pthreadpool)
find_package(OpenMP QUIET COMPONENTS CXX)
if(DNNL_INCLUDE AND DNNL_LIB AND XNNPACK_INCLUDE AND XNNPACK_LIB AND PTHREADPOOL_LIB AND OpenMP_CXX_FOUND)
  add_executable(conv_peers_bench conv_peers_bench.cc)
  target_include_directories(conv_peers_bench PRIVATE ${PROJECT_SOURCE_DIR}/runtime
                             ${DNNL_INCLUDE} ${XNNPACK_INCLUDE})
  target_link_libraries(conv_peers_bench PRIVATE hydra_rt_internal hydra_alloc_counter ${DNNL_LIB} ${XNNPACK_LIB}
                        ${PTHREADPOOL_LIB} OpenMP::OpenMP_CXX)
else()
  message(STATUS "oneDNN / XNNPACK not found: conv_peers_bench is not built")
endif()

# Soak: a long run twice (default, then mlock + pinned threads): latency
# percentiles, deadline overruns, resident set, run-to-run identity.
add_executable(soak_bench soak_bench.cc)
target_include_directories(soak_bench PRIVATE ${PROJECT_SOURCE_DIR}/runtime)
target_link_libraries(soak_bench PRIVATE hydra_tools)
