# The built-in head's glTF export (avatar-tool export-builtin-glb and the test that checks
# the committed assets/avatars/builtin.glb), and the .glb writer it shares with the tests
# that write glTF files: offline code, kept out of the firmware.
add_library(am_builtin_glb STATIC builtin_head_glb.cpp glb_writer.cpp)
target_include_directories(am_builtin_glb PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(am_builtin_glb PUBLIC am_core am_render PkgConfig::NLOHMANN_JSON)
