# Debian packages of an install (scripts/package.sh: `cpack -G DEB` in a
# BUILD_SHARED_LIBS build), one per install component of hydra_install.cmake:
#   libhydra-rt<major>   runtime: libhydra_rt, libhydra_control, libhydra_c
#   libhydra-rt-dev      dev: headers, .so links, CMake package, hydra_rt.pc
#   hydra-rt-tools       tools: the hydra-rt command-line tool
#   python3-hydra-rt     python: the hydra_rt module for /usr/bin/python3
# Library dependencies come from dpkg-shlibdeps.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hydra-rt)
set(CPACK_PACKAGE_VENDOR "hydra-rt")
set(CPACK_PACKAGE_CONTACT "hydra-rt maintainers <hydra-rt@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "embedded runtime for HYDRA robot policies")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev tools python)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The python module links libhydra_rt from the runtime package: dpkg-shlibdeps
# finds it in the build tree, and the component dependency names the package.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/runtime
                                                ${PROJECT_BINARY_DIR}/runtime/c_api)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME libhydra-rt${PROJECT_VERSION_MAJOR})
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION libs)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME libhydra-rt-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME hydra-rt-tools)
set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-hydra-rt)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS "python3 (>= 3.11), python3 (<< 3.12), python3-numpy")

set(CPACK_COMPONENT_RUNTIME_DESCRIPTION "hydra-rt shared libraries (policy, control, C API)")
set(CPACK_COMPONENT_DEV_DESCRIPTION "hydra-rt headers, CMake package and pkg-config file")
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "hydra-rt command-line tool (check, inspect, bench, run)")
set(CPACK_COMPONENT_PYTHON_DESCRIPTION "hydra-rt Python module (hydra_rt)")
set(CPACK_COMPONENT_DEV_DEPENDS runtime)
set(CPACK_COMPONENT_PYTHON_DEPENDS runtime)
include(CPack)
