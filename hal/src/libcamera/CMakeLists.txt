# libcamera camera. API differences between Debian 12's libcamera 0.0.3 and newer releases
# are guarded in the source on <libcamera/version.h>; the version found is reported here.
target_sources(am_hal PRIVATE libcamera_camera.cpp frame_layout.cpp)
target_link_libraries(am_hal PRIVATE PkgConfig::LIBCAMERA)
message(STATUS "libcamera camera: libcamera ${LIBCAMERA_VERSION}")
