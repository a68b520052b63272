# Every library is built twice from one set of objects (compiled once, with
# hidden visibility): the installed hydra_rt / hydra_control (static or
# shared, BUILD_SHARED_LIBS; their interface is include/hydra only and a
# shared build exports only HYDRA_API symbols), and the *_internal static
# libraries the tool (app/), tests and benchmarks link, with runtime/ on
# their path.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)

# hydra_util: status, JSON, CRC; inside both libraries.
add_library(hydra_util_objects OBJECT
  util/status.cc
  util/json.cc
  util/json_fields.cc
  util/regular_file.cc
  util/crc32.cc
  util/log.cc
  util/version.cc
)
target_include_directories(hydra_util_objects PUBLIC ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
find_package(ZLIB REQUIRED)
target_link_libraries(hydra_util_objects PUBLIC ZLIB::ZLIB)
add_library(hydra_util STATIC)
target_link_libraries(hydra_util PUBLIC hydra_util_objects)

# hydra_rt: the policy runtime (blob, arena, kernels, network, preprocessing).
set(HYDRA_FAST_KERNELS
  kernels/fast/conv2d_direct.cc
  kernels/fast/conv2d_winograd.cc
  kernels/fast/conv2d_f16_neon.cc
  kernels/fast/conv2d_bf16.cc
  kernels/fast/conv2d_bf16_mmla.cc
  kernels/fast/fma_peak.cc
  kernels/fast/linear_fast.cc
  kernels/fast/conv2d_int8.cc
  kernels/fast/conv2d_int8_direct.cc
  kernels/fast/conv2d_int8_mmla.cc
  kernels/fast/pixel_major_quantize.cc
  kernels/fast/nhwc_transpose.cc
  kernels/fast/u8_im2col.cc
  kernels/fast/gemm_u8s8_portable.cc
  kernels/fast/gemm_u8s8_vnni.cc
  kernels/fast/gemm_u8s8_avx2.cc
  kernels/fast/gemm_u8s8_dot.cc
  kernels/fast/linear_int8.cc
  kernels/fast/linear_int8_portable.cc
  kernels/fast/linear_int8_vnni.cc
  kernels/fast/linear_int8_avx2.cc
  kernels/fast/linear_int8_dot.cc
  kernels/fast/linear_f16.cc
  kernels/fast/maxpool_fast.cc
  kernels/fast/spatial_softmax_fast.cc
  kernels/quantize.cc
)
# -Wno-maybe-uninitialized: GCC 12 flags its own AVX-512 intrinsic headers.
set_source_files_properties(${HYDRA_FAST_KERNELS} PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=fast;-Wno-psabi;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
# The direct conv copies border rows of a few floats: inline, not as memmove
# calls (GCC's flag; the clang fuzz build does without).
set_property(SOURCE kernels/fast/conv2d_direct.cc APPEND PROPERTY COMPILE_OPTIONS
             "$<$<CXX_COMPILER_ID:GNU>:-fno-tree-loop-distribute-patterns>")
# GCC's scheduling before register allocation hoists every weight load of the
# NEON convs' unrolled steps and then spills accumulators to the stack.
set_property(SOURCE kernels/fast/conv2d_bf16_mmla.cc kernels/fast/conv2d_f16_neon.cc APPEND
             PROPERTY COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fno-schedule-insns>")
# The USMMLA conv's epilogue rounds the product and the sum apart, as the reference.
set_property(SOURCE kernels/fast/conv2d_int8_mmla.cc APPEND PROPERTY COMPILE_OPTIONS
             -ffp-contract=off)
add_library(hydra_rt_objects OBJECT
  blob/blob_reader.cc
  config/model_config.cc
  config/affine_map.cc
  arena/arena_planner.cc
  kernels/reference/conv2d_reference.cc
  kernels/reference/conv2d_f16_reference.cc
  kernels/reference/conv2d_bf16_reference.cc
  kernels/reference/maxpool2d_reference.cc
  kernels/reference/spatial_softmax_reference.cc
  kernels/reference/linear_reference.cc
  kernels/reference/lstm_cell_reference.cc
  kernels/reference/relu_reference.cc
  kernels/reference/tanh_reference.cc
  kernels/reference/conv2d_int16_reference.cc
  kernels/reference/conv2d_int8_reference.cc
  kernels/reference/linear_int8_reference.cc
  kernels/reference/linear_f16_reference.cc
  ${HYDRA_FAST_KERNELS}
  kernels/kernel_table.cc
  kernels/packing/weight_packing.cc
  net/program_builder.cc
  net/tensor_names.cc
  net/op_evaluators.cc
  net/parallel_ops.cc
  util/worker_pool.cc
  preprocess/frame_preprocess.cc
  policy.cc
)
target_include_directories(hydra_rt_objects PUBLIC ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(hydra_rt_objects SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(hydra_rt_objects PUBLIC opencv_core opencv_imgproc Threads::Threads)
add_library(hydra_rt_internal STATIC)
target_link_libraries(hydra_rt_internal PUBLIC hydra_rt_objects hydra_util)

add_subdirectory(control)
add_subdirectory(io)

# Counts a process's heap allocations by interposing malloc (tests and
# benchmarks check that a step allocates nothing); never inside hydra_rt.
add_library(hydra_alloc_counter STATIC util/alloc_counter.cc)
target_include_directories(hydra_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The installed libraries (cmake/hydra_install.cmake installs and exports them).
add_library(hydra_rt $<TARGET_OBJECTS:hydra_rt_objects> $<TARGET_OBJECTS:hydra_util_objects>)
add_library(hydra_control $<TARGET_OBJECTS:hydra_control_objects>
                          $<TARGET_OBJECTS:hydra_io_objects> $<TARGET_OBJECTS:hydra_util_objects>)
foreach(lib hydra_rt hydra_control)
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${lib} PROPERTIES VERSION ${PROJECT_VERSION}
                                          SOVERSION ${PROJECT_VERSION_MAJOR})
endforeach()
target_link_libraries(hydra_rt PRIVATE opencv_core opencv_imgproc Threads::Threads ZLIB::ZLIB)
# The live loop (in hydra_control) steps a Policy.
target_link_libraries(hydra_control PUBLIC hydra_rt PRIVATE fcl ZLIB::ZLIB)
set_target_properties(hydra_rt PROPERTIES EXPORT_NAME rt)
set_target_properties(hydra_control PROPERTIES EXPORT_NAME control)
