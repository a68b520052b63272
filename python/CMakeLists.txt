# hydra_rt, the Python module (pybind11): built when Debian's pybind11 and the
# headers of Python3_EXECUTABLE (/usr/bin/python3 by default: CMakeLists.txt)
# are found. Lands in ${PROJECT_BINARY_DIR}/python (tests/python/test_binding.py
# imports it there).
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "hydra_rt Python module: not built (needs pybind11-dev and python3-dev)")
  return()
endif()
pybind11_add_module(hydra_rt_python hydra_rt_module.cc)
set_target_properties(hydra_rt_python PROPERTIES OUTPUT_NAME hydra_rt
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(hydra_rt_python PRIVATE hydra_rt hydra_control)
# Debian's layout: /usr/lib/python3/dist-packages is on /usr/bin/python3's path
# (not multiarch, whatever CMAKE_INSTALL_LIBDIR is). The module finds the
# libraries of a shared build beside ../.. (<prefix>/lib).
set_target_properties(hydra_rt_python PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
install(TARGETS hydra_rt_python LIBRARY DESTINATION lib/python3/dist-packages COMPONENT python)
