# hal: camera, button and display behind small interfaces; one backend per folder in src/.
add_library(am_hal
  src/factory.cpp
  src/frame_pool.cpp
  src/module_loader.cpp
  src/uri.cpp
  src/sim_timeline.cpp
  src/file/file_camera.cpp
  src/file/clip_reader.cpp
  src/headless/headless_display.cpp
  src/headless/egl_context.cpp
  src/script/script_button.cpp
  src/libcamera/frame_layout.cpp  # pure (no libcamera), tested on every build
)
target_include_directories(am_hal PUBLIC include PRIVATE src)
target_link_libraries(am_hal
  PUBLIC am_core
  PRIVATE PkgConfig::FFMPEG PkgConfig::EGL PkgConfig::GLES libyuv::libyuv Threads::Threads
          ${CMAKE_DL_LIBS})
# Runtime-loaded backends (src/module_loader.h): the installed place, used when the
# executable's own path cannot be read.
target_compile_definitions(am_hal PRIVATE
  AM_HAL_INSTALL_MODULE_DIR="${CMAKE_INSTALL_PREFIX}/lib/avatar-mirror")

# Optional real-hardware backends: ON by default when the library was found. A URI whose
# backend is off is refused at start, naming the option.
option(AM_WITH_LIBCAMERA "libcamera camera backend" ${LIBCAMERA_FOUND})
option(AM_WITH_V4L2 "V4L2 camera backend" ON)
option(AM_WITH_GPIOD "libgpiod button backend" ${LIBGPIOD_FOUND})
if(LIBDRM_FOUND AND GBM_FOUND)
  set(AM_KMS_DEFAULT ON)
else()
  set(AM_KMS_DEFAULT OFF)
endif()
option(AM_WITH_KMS "DRM/KMS display backend" ${AM_KMS_DEFAULT})

foreach(backend libcamera v4l2 gpiod kms)
  string(TOUPPER ${backend} BACKEND)
  if(AM_WITH_${BACKEND} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${backend}/CMakeLists.txt)
    add_subdirectory(src/${backend})
    target_compile_definitions(am_hal PRIVATE AM_HAVE_${BACKEND})
  endif()
endforeach()

# The synthetic camera (src/synthetic/): the one hal backend that draws, a face photo fitted
# to a textured head (synthetic_head.cpp, built on render's mesh, RBF and GL helpers), on its
# own surfaceless EGL context.
option(AM_WITH_SYNTHETIC "synthetic camera backend (a rendered head following a scenario)" ON)
if(AM_WITH_SYNTHETIC)
  target_sources(am_hal PRIVATE src/synthetic/scenario.cpp src/synthetic/synthetic_camera.cpp
                                src/synthetic/synthetic_head.cpp)
  target_link_libraries(am_hal PRIVATE am_render PkgConfig::TOMLPP)
  target_compile_definitions(am_hal PRIVATE AM_HAVE_SYNTHETIC
    AM_SOURCE_ASSETS_DIR="${AM_SOURCE_ASSETS_DIR}" AM_INSTALL_ASSETS_DIR="${AM_INSTALL_ASSETS_DIR}")
endif()
