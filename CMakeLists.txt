cmake_minimum_required(VERSION 3.25)
project(convoy VERSION 0.1.0 LANGUAGES C CXX)  # C: the code idlc generates
include(GNUInstallDirs)

# convoy: one real-time executable per truck running the decentralized iLQR convoy
# controller. Each code folder is one library target; see README.md for the layout.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CONVOY_WERROR "Treat compiler warnings as errors" OFF)
option(CONVOY_BUILD_TESTS "Build unit tests and benchmarks" ON)
set(CONVOY_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Warnings for every target of ours, through one interface target. No -march: the same
# sources build for x86_64 laptops and the aarch64 Jetson (see toolchain/).
add_library(convoy_warnings INTERFACE)
# C++ only: the C that idlc generates is Cyclone's, compiled with its defaults.
target_compile_options(convoy_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough>)
# No fused multiply-add contraction: the same sources then round alike on the Jetson
# (aarch64 has FMA and GCC would fuse by default) and on an x86_64 laptop, so that
# `convoy-log replay` of a truck's log on a laptop can be bit for bit.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
if(CONVOY_WERROR)
  target_compile_options(convoy_warnings INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
endif()

if(CONVOY_SANITIZE)
  add_compile_options(-fsanitize=${CONVOY_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${CONVOY_SANITIZE})
  add_compile_definitions(CONVOY_SANITIZER_BUILD=1)
endif()
# Under TSan every executable of ours carries tests/tsan.supp as its default suppressions
# (TSan's __tsan_default_suppressions hook), so `ctest --test-dir build/tsan` and a
# convoyd started by hand need no TSAN_OPTIONS. Without them each DDS test failed on
# races inside Debian's libddsc, which is not built with TSan.
if(CONVOY_SANITIZE MATCHES "thread")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/tsan.supp)
  file(READ ${PROJECT_SOURCE_DIR}/tests/tsan.supp tsan_suppressions)
  file(WRITE ${CMAKE_BINARY_DIR}/tsan_default_suppressions.cpp
       "// Made by CMakeLists.txt from tests/tsan.supp.\n"
       "extern \"C\" const char* __tsan_default_suppressions();\n"
       "extern \"C\" const char* __tsan_default_suppressions() { return R\"supp(${tsan_suppressions})supp\"; }\n")
  add_library(convoy_tsan_suppressions OBJECT ${CMAKE_BINARY_DIR}/tsan_default_suppressions.cpp)
  link_libraries(convoy_tsan_suppressions)  # every target made from here on
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
# PCL from Debian (libpcl-dev): the LiDAR's cloud type (hal/include/convoy/hal/lidar.hpp) and,
# in perception's benchmark, the CropBox chain our mask is measured against.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)

add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(hal)
add_subdirectory(perception)
add_subdirectory(app)
add_subdirectory(comms)
add_subdirectory(systemd)

include(GNUInstallDirs)
# FULL: the same directory the systemd unit names (/etc with prefix /usr).
install(FILES config/truck.yaml config/controller.yaml config/joystick.yaml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy)
install(DIRECTORY config/scenarios config/dds DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy)
# The tools a field team runs once per convoy: the DDS keys (README, Security and time)
# and each truck's files for convoyd@<i>.service.
install(PROGRAMS toolchain/convoy-keys toolchain/convoy-truck-config DESTINATION ${CMAKE_INSTALL_BINDIR})

# The .deb (cpack --config build/default/CPackConfig.cmake, or `cmake --build build/default
# --target package`): what `cmake --install` installs, under prefix /usr (the default
# preset's), its dependencies Debian's package names: dpkg-shlibdeps finds the libraries
# the binaries link; libddsc0debian among them, which also holds the security plugins; openssl (convoy-keys)
# and iproute2 (the CAN interface's unit) are named here. Files under /etc are conffiles.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME convoy)
set(CPACK_PACKAGE_VENDOR "convoy")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "decentralized iLQR convoy controller for one truck of a robot convoy")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "convoy maintainers <convoy@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)  # CPack asks the build machine's dpkg otherwise
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "openssl, iproute2, systemd")
set(CPACK_STRIP_FILES ON)
file(GLOB_RECURSE convoy_etc_files RELATIVE ${PROJECT_SOURCE_DIR}/config ${PROJECT_SOURCE_DIR}/config/scenarios/*
     ${PROJECT_SOURCE_DIR}/config/dds/*)
set(convoy_conffiles "")
foreach(f truck.yaml controller.yaml joystick.yaml ${convoy_etc_files})
  string(APPEND convoy_conffiles "${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy/${f}\n")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/deb/conffiles "${convoy_conffiles}")
configure_file(toolchain/deb/postinst ${CMAKE_BINARY_DIR}/deb/postinst COPYONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${CMAKE_BINARY_DIR}/deb/conffiles;${CMAKE_BINARY_DIR}/deb/postinst")
include(CPack)

if(CONVOY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
