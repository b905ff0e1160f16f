cmake_minimum_required(VERSION 3.25)
project(avatar-mirror VERSION 0.1.0 DESCRIPTION "Kiosk avatar mirror firmware" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(AM_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(AM_BUILD_TESTS "Build the unit and integration tests" ON)
option(AM_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Firmware installs under /usr with its configuration in /etc (what the .deb and the
# systemd unit expect), unless a prefix is given.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix" FORCE)
endif()
include(GNUInstallDirs)
include(cmake/Dependencies.cmake)

# Linker: mold when it is there (scripts/setup.sh installs it), else the toolchain's
# default (GNU ld); only link time changes. GCC 12 finds mold through -fuse-ld=mold on the
# host; the cross compiler looks for aarch64-linux-gnu-ld.mold, so it is given mold's
# directory of "ld" instead (-B, as mold's documentation says). AM_LINKER=default: GNU ld.
set(AM_LINKER "auto" CACHE STRING "Linker: auto (mold if it works, else the default) or default")
if(AM_LINKER STREQUAL "auto")
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=mold" AM_LINKER_FUSE_LD_MOLD)
  if(AM_LINKER_FUSE_LD_MOLD)
    add_link_options(-fuse-ld=mold)
  elseif(EXISTS /usr/libexec/mold/ld)
    check_linker_flag(CXX "-B/usr/libexec/mold" AM_LINKER_B_MOLD)
    if(AM_LINKER_B_MOLD)
      add_link_options(-B/usr/libexec/mold)
    endif()
  endif()
endif()

add_compile_options(-Wall -Wextra -Wshadow)
if(AM_WERROR)
  add_compile_options(-Werror)
endif()

# Where the bundled assets live when running from the build tree; the installed firmware
# looks in ${CMAKE_INSTALL_FULL_DATADIR}/avatar-mirror instead.
set(AM_SOURCE_ASSETS_DIR "${PROJECT_SOURCE_DIR}/assets")
set(AM_INSTALL_ASSETS_DIR "${CMAKE_INSTALL_FULL_DATADIR}/avatar-mirror")
set(AM_INSTALL_CONFIG "${CMAKE_INSTALL_FULL_SYSCONFDIR}/avatar-mirror/avatar-mirror.toml")

add_subdirectory(core)
add_subdirectory(vision)
add_subdirectory(render)
add_subdirectory(hal)
add_subdirectory(app)
add_subdirectory(tools)

if(AM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AM_BUILD_BENCH AND benchmark_FOUND)
  add_subdirectory(bench)
endif()

# What the .deb installs and how (packaging/package.cmake).
include(packaging/package.cmake)
