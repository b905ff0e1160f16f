# Fuzz targets: libFuzzer programs with clang (-DAM_FUZZ=ON), otherwise the deterministic
# driver, run by ctest on the seed corpus plus seeded mutations.
option(AM_FUZZ "Build the fuzz targets as libFuzzer programs (clang)" OFF)
set(AM_FUZZ_TARGETS config y4m uri status gltf avatar_asset)
set(AM_FUZZ_LIBS_config am_app)
set(AM_FUZZ_LIBS_status am_app)
set(AM_FUZZ_LIBS_y4m am_hal)
set(AM_FUZZ_LIBS_uri am_hal)
set(AM_FUZZ_LIBS_gltf am_render)
set(AM_FUZZ_LIBS_avatar_asset am_render)
foreach(target ${AM_FUZZ_TARGETS})
  if(AM_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${target} fuzz_${target}.cpp driver.cpp)
    add_test(NAME fuzz_${target}
             COMMAND fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} 20000)
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 600)
  endif()
  target_link_libraries(fuzz_${target} PRIVATE ${AM_FUZZ_LIBS_${target}})
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/hal/src)
endforeach()
# The status target writes a scratch file under TMPDIR: none may be left after a run.
if(NOT AM_FUZZ)
  add_test(NAME fuzz_status_cleans_up
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:fuzz_status>
                   -DCORPUS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/status
                   -DDIR=${CMAKE_CURRENT_BINARY_DIR}/fuzz_status_tmp
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/no_leftovers.cmake)
  set_tests_properties(fuzz_status_cleans_up PROPERTIES LABELS fuzz TIMEOUT 120)
endif()
