# DRM/KMS display: libdrm for mode setting and flips, GBM for scanout buffers, EGL on the
# GBM platform with GLES (EGL and GLES are am_hal's already).
target_sources(am_hal PRIVATE kms_io.cpp kms_output.cpp kms_scanout.cpp kms_display.cpp)
target_link_libraries(am_hal PRIVATE PkgConfig::LIBDRM PkgConfig::GBM)
