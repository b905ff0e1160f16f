# The landmark way of finding a model's feature points (avatar-tool prepare-avatar without
# marker nodes or --features) and the tests that hold it to the shipped avatars' nodes:
# offline code, kept out of the firmware.
add_library(am_landmark_features STATIC landmark_features.cpp)
target_include_directories(am_landmark_features PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(am_landmark_features PUBLIC am_core am_render am_vision)
