# Builds tests/consumer/project against deepsig, either through add_subdirectory or through
# an installed package found with find_package(deepsig CONFIG REQUIRED), and runs it.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

if(MODE STREQUAL "find_package")
  run(${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/deepsig-build" -G "${GENERATOR}"
      -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix
      -DDEEPSIG_BUILD_TESTS=OFF -DDEEPSIG_BUILD_BENCHMARKS=OFF -DDEEPSIG_BUILD_EXAMPLES=OFF
      -DDEEPSIG_INSTALL=ON)
  run(${CMAKE_COMMAND} --build "${WORK_DIR}/deepsig-build" --target install)
  run(${CMAKE_COMMAND} -S "${CONSUMER_DIR}/project" -B "${WORK_DIR}/consumer" -G "${GENERATOR}"
      -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DUSE_FIND_PACKAGE=ON)
else()
  run(${CMAKE_COMMAND} -S "${CONSUMER_DIR}/project" -B "${WORK_DIR}/consumer" -G "${GENERATOR}"
      -DCMAKE_CXX_COMPILER=${CXX} -DDEEPSIG_SOURCE_DIR=${SOURCE_DIR} -DUSE_FIND_PACKAGE=OFF)
endif()
run(${CMAKE_COMMAND} --build "${WORK_DIR}/consumer")
run("${WORK_DIR}/consumer/consumer")
message(STATUS "consumer (${MODE}) built and ran")
