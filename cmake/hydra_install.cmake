# install(): the libraries, the public headers, the hydra-rt tool, a CMake
# package (find_package(hydra_rt) -> hydra::rt, hydra::control) and a
# pkg-config file (hydra_rt.pc).
include(CMakePackageConfigHelpers)

# Components (the Debian packages of cmake/hydra_package.cmake): runtime (the
# shared libraries), dev (headers, static archives, .so links, CMake and
# pkg-config files), tools (hydra-rt) and python (the hydra_rt module).
install(TARGETS hydra_rt hydra_control EXPORT hydra_rtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/hydra DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT dev)
install(TARGETS hydra-rt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)

set(HYDRA_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hydra_rt)
install(EXPORT hydra_rtTargets NAMESPACE hydra:: DESTINATION ${HYDRA_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hydra_rtConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/hydra_rtConfig.cmake
                              INSTALL_DESTINATION ${HYDRA_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hydra_rtConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hydra_rtConfig.cmake
              ${PROJECT_BINARY_DIR}/hydra_rtConfigVersion.cmake
        DESTINATION ${HYDRA_CMAKE_DIR} COMPONENT dev)

# A static library needs its private dependencies on the consumer's link line.
if(BUILD_SHARED_LIBS)
  set(HYDRA_PC_PRIVATE_LIBS "")
else()
  set(HYDRA_PC_PRIVATE_LIBS "-lopencv_imgproc -lopencv_core -lfcl -lccd -lz -lpthread")
endif()
file(RELATIVE_PATH HYDRA_PC_UP /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" HYDRA_PC_UP "${HYDRA_PC_UP}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/hydra_rt.pc.in ${PROJECT_BINARY_DIR}/hydra_rt.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/hydra_rt.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
        COMPONENT dev)
