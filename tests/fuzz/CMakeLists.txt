# libFuzzer targets (HYDRA_FUZZ=ON, clang): scripts/fuzz.sh builds and runs them.
function(hydra_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime
                             ${PROJECT_SOURCE_DIR}/tests/cpp ${CMAKE_CURRENT_BINARY_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

hydra_fuzzer(json_fuzzer hydra_util)
hydra_fuzzer(blob_fuzzer hydra_rt_internal)
hydra_fuzzer(npz_fuzzer hydra_io)
hydra_fuzzer(scene_fuzzer hydra_control_internal)
hydra_fuzzer(reference_fuzzer hydra_tools)

# The reference fuzzer checks references against tests/fixtures/tiny.json.
file(READ ${PROJECT_SOURCE_DIR}/tests/fixtures/tiny.json tiny_config)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tiny_config.h
     "// Generated from tests/fixtures/tiny.json.\n#pragma once\nconstexpr char kTinyConfig[] = R\"json(${tiny_config})json\";\n")
