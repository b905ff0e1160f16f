# avatar-tool: offline tools (training, detection on stills, evaluation). One binary,
# one source file per sub-command in src/, each registered in src/main.cpp.
file(GLOB AM_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(avatar-tool ${AM_TOOL_SOURCES})
target_include_directories(avatar-tool PRIVATE src)
add_subdirectory(builtin)
add_subdirectory(landmark_features)
target_link_libraries(avatar-tool PRIVATE am_core am_vision_training am_render am_builtin_glb
                      am_landmark_features)
target_compile_definitions(avatar-tool PRIVATE AM_INSTALL_ASSETS_DIR="${AM_INSTALL_ASSETS_DIR}")
install(TARGETS avatar-tool RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(AM_BUILD_BENCH)
  add_subdirectory(dlib_labels)
endif()

# avatar-deform-loop: the CPU deformation in a loop, for counting its aarch64 instructions
# under qemu (scripts/count-deform-instructions.sh). Generates its 10,000-vertex head with
# tests/common/head_glb.h. Not installed.
add_executable(avatar-deform-loop deform_loop/deform_loop.cpp)
target_include_directories(avatar-deform-loop PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
target_link_libraries(avatar-deform-loop PRIVATE am_core am_render am_builtin_glb PkgConfig::STB)
