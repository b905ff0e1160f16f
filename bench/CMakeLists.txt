# One Google Benchmark program per bench/bench_*.cpp. OpenCV and dlib appear here only as
# the peers we measure against; they are never linked into the firmware.
file(GLOB AM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${AM_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
  target_link_libraries(${name} PRIVATE am_core am_vision am_hal am_render
                        benchmark::benchmark_main ${AM_TEST_OPENCV})
  target_compile_definitions(${name} PRIVATE
    AM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    AM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    AM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AM_HAAR_CASCADE="${AM_HAAR_CASCADE}")
  if(OpenCV_FOUND)
    target_compile_definitions(${name} PRIVATE AM_HAVE_OPENCV)
  endif()
endforeach()
