# libcamera camera, built as a runtime-loaded module (../module_loader.h) so that no
# executable links libcamera: it is dlopen'd on the first libcamera: URI from
# lib/avatar-mirror/camera-libcamera.so (<build>/lib/avatar-mirror in the build tree).
# API differences between Debian 12's libcamera 0.0.3 and newer releases are guarded in
# the source on <libcamera/version.h>; the version found is reported here.
add_library(am_camera_libcamera MODULE module.cpp libcamera_camera.cpp frame_layout.cpp
            ../uri.cpp)
set_target_properties(am_camera_libcamera PROPERTIES
  OUTPUT_NAME camera-libcamera PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/avatar-mirror
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Self-contained: our headers only (no copy of am_hal or am_core is linked in), libcamera.
target_include_directories(am_camera_libcamera PRIVATE
  ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/hal/src
  ${PROJECT_SOURCE_DIR}/core/include)
target_compile_definitions(am_camera_libcamera PRIVATE AM_HAVE_LIBCAMERA)
target_link_libraries(am_camera_libcamera PRIVATE PkgConfig::LIBCAMERA Eigen3::Eigen
                      Threads::Threads)
# Every symbol resolved at link time (not with sanitizers: their runtime comes with the
# executable).
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  target_link_options(am_camera_libcamera PRIVATE -Wl,--no-undefined)
endif()
install(TARGETS am_camera_libcamera LIBRARY DESTINATION lib/avatar-mirror)
# Whatever links am_hal may open a libcamera: URI, so the module is built with it.
add_dependencies(am_hal am_camera_libcamera)
message(STATUS "libcamera camera: libcamera ${LIBCAMERA_VERSION} (module camera-libcamera.so)")
