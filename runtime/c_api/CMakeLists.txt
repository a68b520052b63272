# hydra_c: the C API (include/hydra/c_api.h) over the installed libraries'
# public API; static or shared (BUILD_SHARED_LIBS), exporting only the
# hydra_* functions. Installed beside them: find_package(hydra_rt) -> hydra::c.
add_library(hydra_c c_api.cc)
target_include_directories(hydra_c PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hydra_c PRIVATE hydra_rt hydra_control)
set_target_properties(hydra_c PROPERTIES EXPORT_NAME c CXX_VISIBILITY_PRESET hidden
                                         VISIBILITY_INLINES_HIDDEN ON VERSION ${PROJECT_VERSION}
                                         SOVERSION ${PROJECT_VERSION_MAJOR}
                                         INSTALL_RPATH "$ORIGIN")  # finds libhydra_rt beside it
install(TARGETS hydra_c EXPORT hydra_rtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT dev
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
