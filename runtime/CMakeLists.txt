# hydra_util: status, JSON, CRC; shared by the policy runtime and control.
add_library(hydra_util STATIC
  util/status.cc
  util/json.cc
)
target_include_directories(hydra_util PUBLIC ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
