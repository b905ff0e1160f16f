# Cross build for 64-bit ARM (Raspberry Pi 4/5) on a Debian 12 x86-64 host with Debian's
# crossbuild-essential-arm64 and the arm64 -dev packages installed multiarch, i.e. under
# /usr/lib/aarch64-linux-gnu and /usr/include/aarch64-linux-gnu
# (scripts/setup-cross.sh installs both). Tests run under qemu-user through
# CMAKE_CROSSCOMPILING_EMULATOR. See docs/cross-build.md.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# CPU to tune for. cortex-a72 (Pi 4) code runs on the Pi 5's cortex-a76 too; set
# AM_AARCH64_CPU=cortex-a76 for a Pi 5 only build (it may then use ARMv8.2 instructions).
if(NOT AM_AARCH64_CPU)
  set(AM_AARCH64_CPU cortex-a72)
endif()
set(AM_AARCH64_CPU ${AM_AARCH64_CPU} CACHE STRING "-mcpu for the aarch64 build")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES AM_AARCH64_CPU)
set(CMAKE_C_FLAGS_INIT "-mcpu=${AM_AARCH64_CPU}")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=${AM_AARCH64_CPU}")

# Multiarch: the target's libraries live beside the host's in /usr. Programs are host
# programs; libraries and headers are found only through the aarch64 multiarch paths
# (CMAKE_LIBRARY_ARCHITECTURE), never the x86-64 ones.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# pkg-config: the arm64 .pc files only (plus the architecture-independent ones).
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# ctest, gtest_discover_tests and try_run start target programs through qemu-user. The
# arm64 loader and libraries are the multiarch ones, so qemu needs no -L prefix.
find_program(AM_QEMU_AARCH64 qemu-aarch64)
if(AM_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${AM_QEMU_AARCH64})
endif()
