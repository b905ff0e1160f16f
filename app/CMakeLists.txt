# app: the process. Configuration, stage threads and rings, state machine, command line.
add_library(am_app
  src/config.cpp
  src/frame_adapter.cpp
  src/mirror.cpp
  src/json.cpp
  src/latency.cpp
  src/options.cpp
  src/run_files.cpp
  src/status.cpp
  src/track_csv.cpp
)
target_include_directories(am_app PUBLIC include)
target_link_libraries(am_app
  PUBLIC am_core am_vision am_render am_hal Threads::Threads
  PRIVATE PkgConfig::TOMLPP PkgConfig::NLOHMANN_JSON libyuv::libyuv)
target_compile_definitions(am_app PRIVATE
  AM_INSTALL_CONFIG="${AM_INSTALL_CONFIG}"
  AM_SOURCE_ASSETS_DIR="${AM_SOURCE_ASSETS_DIR}"
  AM_INSTALL_ASSETS_DIR="${AM_INSTALL_ASSETS_DIR}"
  AM_VERSION="${PROJECT_VERSION}")
if(SYSTEMD_FOUND)
  target_link_libraries(am_app PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(am_app PRIVATE AM_HAVE_SYSTEMD)
endif()

add_executable(avatar-mirror src/main.cpp)
target_link_libraries(avatar-mirror PRIVATE am_app)
target_compile_definitions(avatar-mirror PRIVATE
  AM_INSTALL_CONFIG="${AM_INSTALL_CONFIG}" AM_VERSION="${PROJECT_VERSION}")
install(TARGETS avatar-mirror RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
