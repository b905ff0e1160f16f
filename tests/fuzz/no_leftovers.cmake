# Runs a fuzz program with TMPDIR set to a folder of its own and fails if the program leaves
# anything there: a run must clean up its scratch files.
#   cmake -DPROGRAM=... -DCORPUS=... -DDIR=... -P no_leftovers.cmake
file(REMOVE_RECURSE "${DIR}")
file(MAKE_DIRECTORY "${DIR}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E env "TMPDIR=${DIR}" "${PROGRAM}" "${CORPUS}" 50
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${PROGRAM} exited with ${rc}")
endif()
file(GLOB left "${DIR}/*")
if(left)
  message(FATAL_ERROR "${PROGRAM} left behind: ${left}")
endif()
file(REMOVE_RECURSE "${DIR}")
