# V4L2 capture camera. MJPEG decoding (USB webcams) needs libjpeg-turbo; without it the
# backend still builds and refuses MJPEG-only devices with a message saying so.
target_sources(am_hal PRIVATE v4l2_camera.cpp)
if(TURBOJPEG_FOUND)
  target_sources(am_hal PRIVATE mjpeg_decoder.cpp)
  target_compile_definitions(am_hal PRIVATE AM_V4L2_MJPEG)
  target_link_libraries(am_hal PRIVATE PkgConfig::TURBOJPEG)
endif()
