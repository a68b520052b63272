# hydra-rt, the command-line tool, over the internal libraries of runtime/
# (and sim/, whose commands register themselves: command_registry.h).
find_package(CLI11 CONFIG REQUIRED)

# What the commands share with tests and benchmarks: reference files, parity,
# the accuracy table and the blob's metadata.
add_library(hydra_tools STATIC
  reference_inputs.cc
  parity.cc
  accuracy_table.cc
  blob_metadata.cc
)
target_include_directories(hydra_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hydra_tools PUBLIC hydra_rt_internal)

# `hydra-rt segment`, the CLI11 driver and the command registry: a library of
# their own so tests (and sim/'s commands) can call them directly.
add_library(hydra_segment_command STATIC segment_command.cc cli.cc command_registry.cc)
target_include_directories(hydra_segment_command PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hydra_segment_command PUBLIC hydra_io CLI11::CLI11)

# RunControlBench(): `hydra-rt bench --control` and bench/control_bench.
add_library(hydra_control_bench STATIC control_bench.cc)
target_include_directories(hydra_control_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hydra_control_bench PUBLIC hydra_control_internal PRIVATE Eigen3::Eigen)

add_executable(hydra-rt
  main.cc
  check_command.cc
  bench_command.cc
  run_command.cc
  inspect_command.cc
  plot_command.cc
)
# `hydra-rt plot` draws with imgproc and writes the image with imgcodecs.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_include_directories(hydra-rt SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(hydra-rt PRIVATE hydra_tools hydra_segment_command hydra_control_bench
                                       opencv_imgproc opencv_imgcodecs)
# `hydra-rt sim`: an object library, so its registration (a static
# initializer) is linked in although nothing here names it.
if(HYDRA_BUILD_SIM)
  target_link_libraries(hydra-rt PRIVATE hydra_sim_command)
endif()
set_target_properties(hydra-rt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(hydra-rt PRIVATE HYDRA_RT_VERSION="${PROJECT_VERSION}")
