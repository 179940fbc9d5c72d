# Runs the built `deepsig layout FILE --cpp` on one motion file, writes the C++ layout struct it
# prints to WORK_DIR/generated_layout.hpp, and compiles check_layout.cpp against it with the
# suite's warning flags as errors; then runs the program, which checks the struct against the
# text layout `deepsig layout FILE` writes for the same file and binds it to the file's skeleton.
# The channel count, DOFs per channel and joints per channel are read from that text layout
# here and passed to the compiler, so check_layout.cpp static_asserts them.
# Arguments: -DDEEPSIG=<deepsig program> -DCXX=<compiler> -DINPUT=<.bvh/.asf/.amc>
#            -DINCLUDE=<include dir> -DCHECK=<check_layout.cpp> -DWORK_DIR=<scratch folder>
#            [-DNAME=<layout name for --name>] [-DODD_NAME=ON: a name with a leading digit, a
#            quote and a backslash, which the struct name and string literals must survive]
cmake_minimum_required(VERSION 3.21)  # as the project; CMP0054 and friends: if() compares strings as written
foreach(v DEEPSIG CXX INPUT INCLUDE CHECK WORK_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_layout_cpp.cmake: ${v} is not set")
  endif()
endforeach()
if(NOT EXISTS "${DEEPSIG}")
  message(FATAL_ERROR "${DEEPSIG} does not exist: build the example_deepsig target first")
endif()

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(name_args)
if(ODD_NAME)
  set(NAME "3ds\"max\\rig")
endif()
if(DEFINED NAME)
  set(name_args --name "${NAME}")
endif()

set(header "${WORK_DIR}/generated_layout.hpp")
set(text_layout "${WORK_DIR}/rig.layout")
execute_process(COMMAND "${DEEPSIG}" layout "${INPUT}" ${name_args} --cpp -o "${header}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "deepsig layout --cpp failed (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND "${DEEPSIG}" layout "${INPUT}" ${name_args} --cpp
                RESULT_VARIABLE rc OUTPUT_VARIABLE cpp_stdout ERROR_VARIABLE err)
file(READ "${header}" cpp_file)
if(NOT rc EQUAL 0 OR NOT cpp_stdout STREQUAL cpp_file)
  message(FATAL_ERROR "deepsig layout --cpp printed something else than it wrote with -o (${rc}):\n${err}")
endif()
execute_process(COMMAND "${DEEPSIG}" layout "${INPUT}" ${name_args} -o "${text_layout}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "deepsig layout failed (${rc}):\n${out}${err}")
endif()

# The struct's name, from its definition line.
file(STRINGS "${header}" struct_lines REGEX "^struct [A-Za-z][A-Za-z0-9_]* {$")
list(LENGTH struct_lines n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one 'struct NAME {' line in ${header}, found ${n}:\n${cpp_file}")
endif()
string(REGEX REPLACE "^struct ([A-Za-z0-9_]+) {$" "\\1" layout_type "${struct_lines}")

# Channels, DOFs per channel and joints per channel, from the text layout (io/layout_file.hpp:
# `rotations` and `positions` give 3 DOFs per bone, `dofs` 1 per entry).
file(STRINGS "${text_layout}" lines)
set(channels 0)
set(size_list)
set(joint_list)
set(size -1)
set(joint_count 0)
foreach(line IN LISTS lines)
  string(REGEX REPLACE "#.*$" "" line "${line}")
  string(REGEX MATCHALL "[^ \t\r]+" tokens "${line}")
  list(LENGTH tokens ntok)
  if(ntok EQUAL 0)
    continue()
  endif()
  list(GET tokens 0 keyword)
  math(EXPR args "${ntok} - 1")
  if(keyword STREQUAL "channel")
    if(size GREATER_EQUAL 0)
      list(APPEND size_list ${size})
      list(APPEND joint_list ${joint_count})
    endif()
    math(EXPR channels "${channels} + 1")
    set(size 0)
    set(joint_count 0)
  elseif(keyword STREQUAL "rotations" OR keyword STREQUAL "positions")
    math(EXPR size "${size} + 3 * ${args}")
  elseif(keyword STREQUAL "dofs")
    math(EXPR size "${size} + ${args}")
  elseif(keyword STREQUAL "joints")
    math(EXPR joint_count "${joint_count} + ${args}")
  endif()
endforeach()
if(size GREATER_EQUAL 0)
  list(APPEND size_list ${size})
  list(APPEND joint_list ${joint_count})
endif()
if(channels EQUAL 0)
  message(FATAL_ERROR "no channel in ${text_layout}")
endif()
string(REPLACE ";" "," sizes_csv "${size_list}")
string(REPLACE ";" "," joints_csv "${joint_list}")
message(STATUS "${INPUT}: struct ${layout_type}, ${channels} channels of ${sizes_csv} DOFs and ${joints_csv} joints")

set(exe "${WORK_DIR}/check_layout")
execute_process(
  COMMAND ${CXX} -std=c++20 -Wall -Wextra -Wshadow -Wconversion -Werror -fno-diagnostics-color
          -DDEEPSIG_ENABLE_ASSERTS=1 -I${INCLUDE} -I${WORK_DIR}
          -DDEEPSIG_LAYOUT_TYPE=${layout_type} -DEXPECTED_CHANNELS=${channels}
          -DEXPECTED_SIZES=${sizes_csv} -DEXPECTED_JOINTS=${joints_csv}
          ${CHECK} -o ${exe} -pthread
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the output of deepsig layout --cpp does not compile with check_layout.cpp:\n${out}${err}\n"
                      "--- ${header}:\n${cpp_file}")
endif()
execute_process(COMMAND ${exe} "${INPUT}" "${text_layout}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_layout failed (${rc}):\n${out}${err}")
endif()
message(STATUS "${out}")
