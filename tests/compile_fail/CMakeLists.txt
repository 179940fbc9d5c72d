# Compile-fail tests (issue 12): each *.cpp here is a broken layout that must fail to compile
# with ONE error naming the offending entry (bone, DOF, channel, index), for GCC and clang alike.
# The expected output is a regex in the file itself ("// expect: ..."), written to match what
# both compilers print; run_compile_fail.cmake runs the compiler and checks it.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  message(STATUS "deepsig: compile-fail tests need GCC or clang, skipped")
  return()
endif()

file(GLOB DEEPSIG_COMPILE_FAIL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
foreach(src IN LISTS DEEPSIG_COMPILE_FAIL_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME compile_fail_${name}
    COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DSOURCE=${src}
            -DINCLUDE=${PROJECT_SOURCE_DIR}/include -P ${CMAKE_CURRENT_SOURCE_DIR}/run_compile_fail.cmake)
  set_tests_properties(compile_fail_${name} PROPERTIES TIMEOUT 120 LABELS compile_fail)
endforeach()
