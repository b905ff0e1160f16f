# label-with-dlib: an offline labelling program (dlib's detector and 68-point model) for the
# landmark cascade's training photos. Built with the benchmarks, where dlib is already the
# peer, and only when Debian's libdlib-dev and libdlib-data are there; never installed.
pkg_check_modules(DLIB QUIET dlib-1)
find_file(AM_DLIB_SHAPE_MODEL shape_predictor_68_face_landmarks.dat PATHS /usr/share/dlib)
if(DLIB_FOUND AND AM_DLIB_SHAPE_MODEL)
  # Not in the default build: only the asset rebuild (assets/README-vision.md) needs it.
  add_executable(label-with-dlib EXCLUDE_FROM_ALL label_with_dlib.cpp)
  target_link_libraries(label-with-dlib PRIVATE am_core ${DLIB_LDFLAGS})
  target_compile_definitions(label-with-dlib PRIVATE AM_DLIB_SHAPE_MODEL="${AM_DLIB_SHAPE_MODEL}")
endif()
