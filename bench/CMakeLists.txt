# One Google Benchmark program per bench/bench_*.cpp. OpenCV and dlib appear here only as
# the peers we measure against; they are never linked into the firmware.
# dlib (Debian libdlib-dev, model in libdlib-data) is the peer of bench_landmarks only; when
# it is absent that bench builds without its dlib part.
pkg_check_modules(DLIB QUIET dlib-1)
find_file(AM_DLIB_SHAPE_MODEL shape_predictor_68_face_landmarks.dat PATHS /usr/share/dlib)
file(GLOB AM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${AM_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  # tests/common's scenes and helpers, and vision's internals (the stages measured one by one).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common
                             ${PROJECT_SOURCE_DIR}/vision/src)
  target_link_libraries(${name} PRIVATE am_core am_vision_training am_hal am_render
                        benchmark::benchmark_main ${AM_TEST_OPENCV})
  target_compile_definitions(${name} PRIVATE
    AM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    AM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    AM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AM_HAAR_CASCADE="${AM_HAAR_CASCADE}")
  if(OpenCV_FOUND)
    target_compile_definitions(${name} PRIVATE AM_HAVE_OPENCV)
  endif()
  if(name MATCHES "^bench_avatar(_asset)?$")
    # Write their glTF input with tests/common/glb_fixtures.h (stb_image_write and the tools'
    # .glb writer).
    target_link_libraries(${name} PRIVATE PkgConfig::STB am_builtin_glb am_landmark_features)
  endif()
  if(name STREQUAL "bench_landmarks" AND DLIB_FOUND AND AM_DLIB_SHAPE_MODEL)
    # DLIB_LDFLAGS, not an imported target: that would drop the absolute BLAS/LAPACK paths.
    target_link_libraries(${name} PRIVATE ${DLIB_LDFLAGS})
    target_compile_definitions(${name} PRIVATE AM_HAVE_DLIB AM_DLIB_SHAPE_MODEL="${AM_DLIB_SHAPE_MODEL}")
  endif()
endforeach()
