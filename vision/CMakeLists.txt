# vision: pure computation on images (Eigen only; no hal, no GL).
file(GLOB AM_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The assets' training and the labelled data it reads: for avatar-tool and the tests, never
# linked into the firmware.
set(AM_VISION_TRAINING_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/eigenface_training.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/landmark_training.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/skin_labels.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/skin_training.cpp)
list(REMOVE_ITEM AM_VISION_SOURCES ${AM_VISION_TRAINING_SOURCES})
add_library(am_vision ${AM_VISION_SOURCES})
# include/vision/ holds what other modules use (the tracker, its result and parameters, the
# detector, landmarks, skin and eigenfaces for the tools); src/ the internals (pyramid, LK,
# head and feature trackers, motion map...). Includes name a public header by its path
# ("vision/tracker.h") and an internal one by its bare name ("head_pose.h"); the tests and
# benches that reach the internals add src/ to their include path.
target_include_directories(am_vision PUBLIC include PRIVATE src)
target_link_libraries(am_vision PUBLIC am_core Eigen3::Eigen)
# Hot loops: let GCC vectorise at -O2 too, and say what it did with AM_VEC_REPORT=ON.
# -fno-trapping-math: nothing here unmasks floating-point exceptions, so a comparison or a
# conversion may run on every lane (the samplers' clamps, flow_sample.cpp); it changes no
# result (no reassociation, unlike -ffast-math).
target_compile_options(am_vision PRIVATE -O3 -fno-trapping-math)
option(AM_VEC_REPORT "Print GCC's vectorisation report for vision/" OFF)
if(AM_VEC_REPORT)
  target_compile_options(am_vision PRIVATE -fopt-info-vec-optimized)
endif()

add_library(am_vision_training ${AM_VISION_TRAINING_SOURCES})
target_include_directories(am_vision_training PRIVATE src)
target_link_libraries(am_vision_training PUBLIC am_vision)
target_compile_options(am_vision_training PRIVATE -O3)
