# vision: pure computation on images (Eigen only; no hal, no GL).
file(GLOB AM_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(am_vision ${AM_VISION_SOURCES})
target_include_directories(am_vision PUBLIC include)
target_link_libraries(am_vision PUBLIC am_core Eigen3::Eigen)
# Hot loops: let GCC vectorise at -O2 too, and say what it did with AM_VEC_REPORT=ON.
target_compile_options(am_vision PRIVATE -O3)
option(AM_VEC_REPORT "Print GCC's vectorisation report for vision/" OFF)
if(AM_VEC_REPORT)
  target_compile_options(am_vision PRIVATE -fopt-info-vec-optimized)
endif()
