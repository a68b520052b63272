# Cross-compiles for aarch64 Linux with Debian's cross toolchain
# (crossbuild-essential-arm64). Libraries come from HYDRA_AARCH64_SYSROOT, a
# directory of extracted arm64 Debian packages (scripts/aarch64_test.sh makes
# it); test binaries run under qemu-aarch64 with that directory as their root.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

if(NOT HYDRA_AARCH64_SYSROOT)
  set(HYDRA_AARCH64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../build-aarch64-sysroot")
endif()
get_filename_component(HYDRA_AARCH64_SYSROOT "${HYDRA_AARCH64_SYSROOT}" ABSOLUTE)
# try_compile re-reads this file; pass the sysroot on to it.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES HYDRA_AARCH64_SYSROOT)

# Headers and libraries from the sysroot only; programs from the host.
set(CMAKE_FIND_ROOT_PATH "${HYDRA_AARCH64_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The compiler keeps its own libc (/usr/aarch64-linux-gnu); the linker finds
# the sysroot libraries' own dependencies here (a few, such as GDAL's
# armadillo and HDF4, live in plain /usr/lib).
set(_hydra_libdirs "${HYDRA_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu:${HYDRA_AARCH64_SYSROOT}/lib/aarch64-linux-gnu:${HYDRA_AARCH64_SYSROOT}/usr/lib")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_hydra_libdirs}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_hydra_libdirs}")

# ctest and gtest_discover_tests run every test executable through this;
# -cpu max has the FP16 arithmetic and SDOT the fast kernels use.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -cpu max -L "${HYDRA_AARCH64_SYSROOT}")
