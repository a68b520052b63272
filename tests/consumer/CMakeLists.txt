# An out-of-tree program built against an installed hydra-rt
# (scripts/install_test.sh): find_package(hydra_rt) and hydra::rt / hydra::control.
cmake_minimum_required(VERSION 3.18)
project(hydra_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(hydra_rt 0.1 REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE hydra::rt hydra::control)
