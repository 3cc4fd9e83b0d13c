# Cross toolchain for the trucks' NVIDIA Jetson (aarch64) on Debian 12's multiarch:
#   toolchain/setup.sh --cross aarch64
#   cmake --preset aarch64 && cmake --build --preset aarch64 && ctest --preset aarch64
# The tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR); host tools (idlc, node,
# systemd-analyze) are the host's. No CPU-specific flags: the code stays portable; tune
# with -mcpu on the target if wanted.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# setup.sh's overlay (PCL's, yaml-cpp's and flann's CMake and pkg-config files, which
# Debian's amd64 and arm64 -dev packages cannot share a system for) comes first.
# The same place as setup.sh's: CONVOY_CROSS_OVERLAY in the environment, else its default.
if(DEFINED ENV{CONVOY_CROSS_OVERLAY} AND NOT "$ENV{CONVOY_CROSS_OVERLAY}" STREQUAL "")
  set(convoy_overlay_default "$ENV{CONVOY_CROSS_OVERLAY}")
else()
  set(convoy_overlay_default "/opt/convoy-cross/aarch64")
endif()
set(CONVOY_CROSS_OVERLAY "${convoy_overlay_default}" CACHE PATH "setup.sh --cross aarch64's overlay of arm64 -dev files")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES CONVOY_CROSS_OVERLAY)  # try_compile reads this file again
if(NOT EXISTS "${CONVOY_CROSS_OVERLAY}/.convoy-overlay")
  message(FATAL_ERROR "aarch64 cross build: no overlay at ${CONVOY_CROSS_OVERLAY}: run toolchain/setup.sh --cross aarch64 first")
endif()
set(CMAKE_FIND_ROOT_PATH "${CONVOY_CROSS_OVERLAY}" / /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config: the arm64 .pc files (the overlay's first), none of the host's.
set(ENV{PKG_CONFIG_LIBDIR}
    "${CONVOY_CROSS_OVERLAY}/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# The tests run under qemu (no binfmt_misc needed), with the arm64 loader and libraries.
find_program(CONVOY_QEMU_AARCH64 qemu-aarch64 PATHS /usr/bin NO_CMAKE_FIND_ROOT_PATH)
if(CONVOY_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${CONVOY_QEMU_AARCH64};-L;/usr/aarch64-linux-gnu")
endif()
