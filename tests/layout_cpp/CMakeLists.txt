# `deepsig layout FILE --cpp` (issue 12: its output was not compiled in CI). Each test runs the
# built deepsig program on a motion file shipped in data/, compiles the C++ layout struct it
# prints with check_layout.cpp (static_asserts: a valid SkeletonLayout with the channel count
# and sizes of the text layout for the same file) and runs the result, which compares the
# struct with the text layout and binds it to the file's skeleton (run_layout_cpp.cmake).
# The deepsig program is this build's example_deepsig target ($<TARGET_FILE:...>, as the
# command-line tests get DEEPSIG_CLI_PATH); it is built with the rest (`make`, or
# `make example_deepsig` before `ctest -R layout_cpp`).
if(NOT TARGET example_deepsig)
  message(STATUS "deepsig: examples are off, so the layout --cpp tests are not built")
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  message(STATUS "deepsig: layout --cpp tests need GCC or clang, skipped")
  return()
endif()

# deepsig_layout_cpp_test(NAME DATA_FILE [-DNAME=... | -DODD_NAME=ON]): DATA_FILE relative to data/.
function(deepsig_layout_cpp_test name data_file)
  add_test(NAME layout_cpp_${name}
    COMMAND ${CMAKE_COMMAND} -DDEEPSIG=$<TARGET_FILE:example_deepsig> -DCXX=${CMAKE_CXX_COMPILER}
            -DINPUT=${PROJECT_SOURCE_DIR}/data/${data_file} -DINCLUDE=${PROJECT_SOURCE_DIR}/include
            -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_layout.cpp
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/${name} ${ARGN}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_layout_cpp.cmake)
  set_tests_properties(layout_cpp_${name} PROPERTIES TIMEOUT 300 LABELS layout_cpp)
endfunction()

deepsig_layout_cpp_test(cmu_bvh cmu/bvh/01_01.bvh)               # CMU BVH names, default name Hips
deepsig_layout_cpp_test(max_bvh cmu/bvh/131_01.bvh -DODD_NAME=ON) # 3ds Max names; a name C++ cannot take as is
deepsig_layout_cpp_test(cmu_asf cmu/asf/16.asf)                  # an ASF skeleton alone (name VICON)
deepsig_layout_cpp_test(cmu_amc cmu/amc/16_15.amc -DNAME=cmu62)  # an AMC, its ASF found beside it
# A rest pose lying along x (tests/data/lying_rig.bvh): the struct gets size_joints.
deepsig_layout_cpp_test(lying_bvh ../tests/data/lying_rig.bvh -DNAME=lying)
