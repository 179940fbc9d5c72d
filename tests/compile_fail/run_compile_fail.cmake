# Compiles one snippet of tests/compile_fail with the suite's compiler (-fsyntax-only, the
# warning flags of the build) and checks the outcome the snippet states in its comments:
#   // expect: <regex>     the compiler output must match (every such line); the file must
#                          fail to compile, with exactly one "error:" line (no cascade)
#   // expect-success      the file must compile cleanly (a control for the include path)
# Arguments: -DCXX=<compiler> -DSOURCE=<file.cpp> -DINCLUDE=<include dir>.
foreach(v CXX SOURCE INCLUDE)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_compile_fail.cmake: ${v} is not set")
  endif()
endforeach()

execute_process(
  COMMAND ${CXX} -std=c++20 -fsyntax-only -Wall -Wextra -Wshadow -Wconversion -Werror
          -fno-diagnostics-color -I${INCLUDE} ${SOURCE}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(log "${out}${err}")

file(STRINGS "${SOURCE}" expect_success REGEX "^// expect-success")
if(expect_success)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${SOURCE} should compile but did not:\n${log}")
  endif()
  message(STATUS "${SOURCE}: compiles, as expected")
  return()
endif()

if(rc EQUAL 0)
  message(FATAL_ERROR "${SOURCE} should not compile but did")
endif()
file(STRINGS "${SOURCE}" expects REGEX "^// expect: ")
if(NOT expects)
  message(FATAL_ERROR "${SOURCE} has no '// expect: <regex>' line")
endif()
foreach(line IN LISTS expects)
  string(REGEX REPLACE "^// expect: " "" regex "${line}")
  if(NOT log MATCHES "${regex}")
    message(FATAL_ERROR "${SOURCE}: the compiler output does not match '${regex}':\n${log}")
  endif()
endforeach()
string(REGEX MATCHALL "error:" errors "${log}")
list(LENGTH errors n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "${SOURCE}: ${n} errors, expected exactly one (a cascade?):\n${log}")
endif()
message(STATUS "${SOURCE}: one error, naming the entry:\n${log}")
