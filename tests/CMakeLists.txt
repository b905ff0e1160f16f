# One GoogleTest executable per module folder (tests/<module>/*.cpp), discovered by ctest.
include(GoogleTest)
set(AM_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

function(am_test_module name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${name} ${sources} common/alloc_counter.cpp)
  target_include_directories(test_${name} PRIVATE common)
  # The modules' internals (<module>/src), for the tests that reach them: "v4l2/v4l2_camera.h",
  # "head_pose.h".
  if(name MATCHES "^(vision|integration)$")
    target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/vision/src)
  endif()
  if(name MATCHES "^(hal|render|integration)$")
    target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/hal/src)
  endif()
  target_link_libraries(test_${name} PRIVATE GTest::gtest_main GTest::gmock ${ARGN})
  target_compile_definitions(test_${name} PRIVATE
    AM_TEST_DATA_DIR="${AM_TEST_DATA_DIR}"
    AM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AM_BINARY_DIR="${PROJECT_BINARY_DIR}"
    AM_MIRROR_EXE="$<TARGET_FILE:avatar-mirror>"
    AM_TOOL_EXE="$<TARGET_FILE:avatar-tool>"
    AM_HAAR_CASCADE="${AM_HAAR_CASCADE}")
  if(OpenCV_FOUND)
    target_compile_definitions(test_${name} PRIVATE AM_HAVE_OPENCV)
  endif()
  # Tests that draw with Mesa have a label ending in "-gl" (one label each: a list does
  # not survive gtest_discover_tests): llvmpipe leaks 112 bytes in its shader JIT at the
  # first draw, so the ASan run checks them with leak detection off (ctest -L gl / -LE gl
  # match labels by regular expression).
  if(name STREQUAL "integration")
    set(label "${name}-gl")
  else()
    set(label "${name}")
  endif()
  if(name STREQUAL "render")
    # Per test: only these draw (the others load meshes, build the RBF and the synthetic
    # head on the CPU, so they run with leak detection under ASan and need no GPU).
    set(gl_tests "AvatarGolden.*:AvatarGl.*:AvatarDemo.RendersTheScriptHeadless:SyntheticCamera.*")
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         TEST_FILTER "-${gl_tests}" PROPERTIES LABELS "render" TIMEOUT 600)
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         TEST_FILTER "${gl_tests}" PROPERTIES LABELS "render-gl" TIMEOUT 600)
  elseif(name STREQUAL "app")
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         TEST_FILTER "-MirrorProcess*" PROPERTIES LABELS "${label}" TIMEOUT 600)
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         TEST_FILTER "MirrorProcess*" TEST_SUFFIX ".process"
                         PROPERTIES LABELS "app-gl" TIMEOUT 600)
  else()
    gtest_discover_tests(test_${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS "${label}" TIMEOUT 600)
  endif()
endfunction()

# A scripted visitor for the avatar tests and their demo clip (common/avatar_demo.h): test
# code, so it stays out of the firmware's render library.
add_library(am_avatar_demo STATIC common/avatar_demo.cpp)
target_include_directories(am_avatar_demo PUBLIC common)
target_link_libraries(am_avatar_demo PUBLIC am_render)

am_test_module(core am_core)
am_test_module(vision am_vision_training ${AM_TEST_OPENCV})
am_test_module(render am_render am_hal am_avatar_demo am_builtin_glb am_landmark_features
               PkgConfig::STB)
am_test_module(hal am_hal)
# The app tests write glTF heads (common/head_glb.h: stb_image_write and the tools' .glb
# writer).
am_test_module(app am_app am_builtin_glb PkgConfig::STB)
am_test_module(tools am_core am_vision_training)
# Whole stages together on the synthetic camera (it draws with Mesa).
am_test_module(integration am_hal am_vision_training am_render)
# Tests that run the programs as a user would need them built first.
foreach(t test_app test_hal test_render test_vision test_tools)
  if(TARGET ${t})
    add_dependencies(${t} avatar-mirror avatar-tool)
  endif()
endforeach()
add_subdirectory(fuzz)
