# render: avatar mesh, deformation and GLES drawing into the current EGL context (never hal).
file(GLOB AM_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(am_render ${AM_RENDER_SOURCES})
target_include_directories(am_render PUBLIC include)
target_link_libraries(am_render PUBLIC am_core Eigen3::Eigen PkgConfig::GLES)

# --- avatar mesh loader (.obj): Debian libtinyobjloader-dev ships a CMake config.
find_package(tinyobjloader CONFIG REQUIRED)
target_link_libraries(am_render PRIVATE tinyobjloader::tinyobjloader)

# --- glTF 2.0 loader: Debian libtinygltf-dev's header, compiled into this library
# (render/src/gltf_model.cpp defines TINYGLTF_IMPLEMENTATION) with its file access and image
# decoding replaced, so Debian's libtinygltf.so (built with the defaults) is not linked.
# tinygltf needs nlohmann/json and stb_image, both Debian packages.
target_include_directories(am_render SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR})
target_link_libraries(am_render PRIVATE PkgConfig::STB PkgConfig::NLOHMANN_JSON)
