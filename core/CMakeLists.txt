# core: the few value types every module shares (images, frames, pose, results, image files)
# and the process log.
add_library(am_core
  src/crc32.cpp
  src/frame.cpp
  src/image_io.cpp
  src/input_file.cpp
  src/log.cpp
  src/pose.cpp
  src/standard_fds.cpp
)
target_include_directories(am_core PUBLIC include)
target_link_libraries(am_core PUBLIC Eigen3::Eigen PRIVATE libyuv::libyuv PkgConfig::STB)
