# Every dependency is a Debian package (scripts/setup.sh installs them by name).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(NLOHMANN_JSON REQUIRED IMPORTED_TARGET nlohmann_json)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLES REQUIRED IMPORTED_TARGET glesv2)

find_path(LIBYUV_INCLUDE_DIR libyuv.h REQUIRED)
find_library(LIBYUV_LIBRARY yuv REQUIRED)
add_library(libyuv::libyuv UNKNOWN IMPORTED)
set_target_properties(libyuv::libyuv PROPERTIES IMPORTED_LOCATION "${LIBYUV_LIBRARY}"
                      INTERFACE_INCLUDE_DIRECTORIES "${LIBYUV_INCLUDE_DIR}")
# tinygltf (libtinygltf-dev): its header only; render compiles the implementation itself.
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)

# Optional hardware backends: each defaults to ON when its library is found.
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
pkg_check_modules(LIBGPIOD IMPORTED_TARGET libgpiod)
pkg_check_modules(LIBDRM IMPORTED_TARGET libdrm)
pkg_check_modules(GBM IMPORTED_TARGET gbm)
pkg_check_modules(TURBOJPEG IMPORTED_TARGET libturbojpeg)
pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)

# Tests and benchmarks only (never linked into the firmware).
if(AM_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(AM_BUILD_BENCH)
  find_package(benchmark QUIET)
endif()

# OpenCV as a reference in tests and benchmarks. Debian's module packages
# (libopencv-video-dev, ...) ship no CMake config, so the modules are found one by one.
set(AM_OPENCV_MODULES core imgproc video objdetect)
set(OpenCV_FOUND TRUE)
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
if(NOT OpenCV_INCLUDE_DIR)
  set(OpenCV_FOUND FALSE)
endif()
foreach(module ${AM_OPENCV_MODULES})
  find_library(OpenCV_${module}_LIBRARY opencv_${module})
  if(OpenCV_${module}_LIBRARY AND OpenCV_FOUND)
    add_library(opencv::${module} UNKNOWN IMPORTED)
    set_target_properties(opencv::${module} PROPERTIES
      IMPORTED_LOCATION "${OpenCV_${module}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIR}")
  else()
    set(OpenCV_FOUND FALSE)
  endif()
endforeach()
find_file(AM_HAAR_CASCADE haarcascade_frontalface_default.xml
          PATHS /usr/share/opencv4/haarcascades /usr/share/opencv/haarcascades)
# The OpenCV targets tests and benchmarks link, empty when OpenCV is absent.
set(AM_TEST_OPENCV)
if(OpenCV_FOUND)
  foreach(module ${AM_OPENCV_MODULES})
    list(APPEND AM_TEST_OPENCV opencv::${module})
  endforeach()
endif()
