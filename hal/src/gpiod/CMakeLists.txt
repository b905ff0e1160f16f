# GPIO button over libgpiod. v1 (Debian 12 / Raspberry Pi OS bookworm: 1.6) and v2 have
# different APIs; the version pkg-config reports picks the branch in gpio_line.cpp.
target_sources(am_hal PRIVATE debouncer.cpp gpio_line.cpp gpiod_button.cpp)
target_link_libraries(am_hal PRIVATE PkgConfig::LIBGPIOD)
if(LIBGPIOD_VERSION VERSION_GREATER_EQUAL 2)
  target_compile_definitions(am_hal PRIVATE AM_GPIOD_V2)
  message(STATUS "gpiod button: libgpiod ${LIBGPIOD_VERSION} (v2 API)")
else()
  message(STATUS "gpiod button: libgpiod ${LIBGPIOD_VERSION} (v1 API)")
endif()
