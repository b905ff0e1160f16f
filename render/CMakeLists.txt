# render: avatar mesh, deformation and GLES drawing into the current EGL context (never hal).
file(GLOB AM_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(am_render ${AM_RENDER_SOURCES})
target_include_directories(am_render PUBLIC include)
target_link_libraries(am_render PUBLIC am_core Eigen3::Eigen PkgConfig::GLES)

# --- avatar mesh loader (render engineer): Debian libtinyobjloader-dev ships a CMake config.
find_package(tinyobjloader CONFIG REQUIRED)
target_link_libraries(am_render PRIVATE tinyobjloader::tinyobjloader)
