# One executable per test file (tests/<stage>/test_<header>.cpp mirrors include/deepsig/),
# discovered by glob so adding a test file needs no CMake edit.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE DEEPSIG_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp")
# The command-line tests drive the example program; without examples they cannot run.
if(NOT TARGET example_deepsig)
  list(FILTER DEEPSIG_TEST_SOURCES EXCLUDE REGEX "/cli/")
  message(STATUS "deepsig: examples are off, so the tests of the deepsig command are not built")
endif()

# Where tests find the sample data shipped in the repo, and the larger corpus (optional).
set(DEEPSIG_SAMPLE_DIR "${PROJECT_SOURCE_DIR}/data")
set(DEEPSIG_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

# Users build the library with asserts off (Release, NDEBUG): DEEPSIG_TEST_ASSERTS=OFF builds the
# suite that way (CI runs it once so), so every check that guards user data is shown to work
# without DEEPSIG_ASSERT. Tests of the asserts themselves skip then.
option(DEEPSIG_TEST_ASSERTS "Build the unit tests with DEEPSIG_ASSERT enabled" ON)
if(DEEPSIG_TEST_ASSERTS)
  set(DEEPSIG_TEST_ASSERT_DEFINE DEEPSIG_ENABLE_ASSERTS=1)
else()
  set(DEEPSIG_TEST_ASSERT_DEFINE DEEPSIG_ENABLE_ASSERTS=0 NDEBUG)
  message(STATUS "deepsig: unit tests built with DEEPSIG_ASSERT off")
endif()

# Which build the tests run in, for results that depend on it (test_training_pinned.cpp: FMA
# contraction differs between compilers and optimization levels).
set(DEEPSIG_TEST_BUILD_CONFIG "${CMAKE_CXX_COMPILER_ID}-${CMAKE_BUILD_TYPE}")
if(DEEPSIG_SANITIZE)
  string(APPEND DEEPSIG_TEST_BUILD_CONFIG "-sanitized")
endif()

foreach(src IN LISTS DEEPSIG_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(stage ${dir} NAME)
  set(target ${stage}_${name})
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    ${DEEPSIG_TEST_ASSERT_DEFINE}
    DEEPSIG_TEST_BUILD_CONFIG="${DEEPSIG_TEST_BUILD_CONFIG}"
    DEEPSIG_SAMPLE_DIR="${DEEPSIG_SAMPLE_DIR}"
    DEEPSIG_TEST_DATA_DIR="${DEEPSIG_TEST_DATA_DIR}"
    DEEPSIG_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(TARGET example_deepsig)
    target_compile_definitions(${target} PRIVATE DEEPSIG_CLI_PATH="$<TARGET_FILE:example_deepsig>")
    add_dependencies(${target} example_deepsig)
  endif()
  if(TARGET example_custom_layout)
    target_compile_definitions(${target} PRIVATE DEEPSIG_CUSTOM_LAYOUT_PATH="$<TARGET_FILE:example_custom_layout>")
    add_dependencies(${target} example_custom_layout)
  endif()
  deepsig_target_defaults(${target})
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "DEEPSIG_TEST_TMP_DIR=${CMAKE_CURRENT_BINARY_DIR}/tmp")
endforeach()
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")

# The results page (viz/html.hpp) in a real browser: tests/viz/chromium_check.py has headless
# Chromium draw the page viz_test_html writes and checks every panel has figure pixels and the
# script reported no error. It skips (exit 77) where no Chromium is found or can be installed.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND AND TARGET viz_test_html)
  add_test(NAME viz_chromium_check
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viz/chromium_check.py $<TARGET_FILE:viz_test_html>
            ${CMAKE_CURRENT_BINARY_DIR}/tmp/chromium_check)
  set_tests_properties(viz_chromium_check PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# The kernels are compiled for every kernel set inside the headers and chosen at run time
# (include/deepsig/math/cpu.hpp); the normal test binaries above run every kernel test once per
# set the CPU supports (test names "KernelSets/<Suite>.<Test>/<set>"). What they cannot cover is
# the compile-time path, DEEPSIG_NO_DISPATCH with -march flags (one kernel set chosen by the
# compiler's macros, no target regions). So the kernel-dependent tests, and the model tests
# (issue 8: models trained and loaded under the compile-time kernels), are built once more with
# -march=native and DEEPSIG_NO_DISPATCH, test names prefixed "native.", where the compiler can
# target this machine (a probe program decides at configure time). The library target itself
# never gets these flags.
set(DEEPSIG_ISA_TESTS math/test_gemm.cpp math/test_random.cpp learn/test_rbm.cpp learn/test_encoder.cpp
    learn/test_model.cpp learn/test_model_io.cpp learn/test_training_pinned.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(_isa_flag "-march=native")
  try_run(_isa_run _isa_compile "${CMAKE_CURRENT_BINARY_DIR}/isa_probe_native"
          "${CMAKE_CURRENT_SOURCE_DIR}/isa/isa_probe.cpp" COMPILE_DEFINITIONS ${_isa_flag})
  if(NOT _isa_compile OR NOT _isa_run EQUAL 0)
    message(STATUS "deepsig: native tests skipped (compiler or CPU without AVX2 under ${_isa_flag})")
  else()
    foreach(rel IN LISTS DEEPSIG_ISA_TESTS)
      get_filename_component(name ${rel} NAME_WE)
      get_filename_component(stage ${rel} DIRECTORY)
      set(target ${stage}_${name}_native)
      add_executable(${target} ${rel})
      target_link_libraries(${target} PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
      target_compile_definitions(${target} PRIVATE ${DEEPSIG_TEST_ASSERT_DEFINE} DEEPSIG_NO_DISPATCH=1
        DEEPSIG_TEST_BUILD_CONFIG="${DEEPSIG_TEST_BUILD_CONFIG}-native"
        DEEPSIG_SAMPLE_DIR="${DEEPSIG_SAMPLE_DIR}"
        DEEPSIG_TEST_DATA_DIR="${DEEPSIG_TEST_DATA_DIR}" DEEPSIG_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
      target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_options(${target} PRIVATE ${_isa_flag})
      deepsig_target_defaults(${target})
      gtest_discover_tests(${target} TEST_PREFIX "native." DISCOVERY_TIMEOUT 60
        PROPERTIES ENVIRONMENT "DEEPSIG_TEST_TMP_DIR=${CMAKE_CURRENT_BINARY_DIR}/tmp")
    endforeach()
  endif()
endif()

# The ODR test: translation units that all include everything, linked together. odr_v4.cpp is
# built with -march=x86-64-v4 where the compiler accepts it (the others with default flags): it
# packs a matrix that a default-flags file multiplies with, which must give the exact result
# (before run-time dispatch the two files disagreed silently on the panel layout).
add_executable(odr_test odr/odr_a.cpp odr/odr_b.cpp odr/odr_v4.cpp)
target_link_libraries(odr_test PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # Only where this machine can run AVX-512: the linker may keep that file's copy of any inline
  # function (the kernels are safe, they are namespaced per set; the rest of the code is not).
  try_run(_odr_v4_run _odr_v4_compile "${CMAKE_CURRENT_BINARY_DIR}/isa_probe_v4"
          "${CMAKE_CURRENT_SOURCE_DIR}/isa/isa_probe.cpp" COMPILE_DEFINITIONS -march=x86-64-v4)
  if(_odr_v4_compile AND _odr_v4_run EQUAL 0)
    set_source_files_properties(odr/odr_v4.cpp PROPERTIES COMPILE_OPTIONS -march=x86-64-v4)
    target_compile_definitions(odr_test PRIVATE DEEPSIG_ODR_V4_FLAGS=1)
  endif()
endif()
deepsig_target_defaults(odr_test)
gtest_discover_tests(odr_test)

# Consumer tests: a tiny project that uses deepsig through add_subdirectory, and one that
# uses the installed package through find_package(deepsig CONFIG REQUIRED).
set(_consumer_src "${CMAKE_CURRENT_SOURCE_DIR}/consumer")
add_test(NAME consumer_add_subdirectory
  COMMAND ${CMAKE_COMMAND} -DMODE=add_subdirectory -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DCONSUMER_DIR=${_consumer_src} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_subdir
          -DCXX=${CMAKE_CXX_COMPILER} -DGENERATOR=${CMAKE_GENERATOR}
          -P ${_consumer_src}/run_consumer.cmake)
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND} -DMODE=find_package -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DCONSUMER_DIR=${_consumer_src} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_pkg
          -DCXX=${CMAKE_CXX_COMPILER} -DGENERATOR=${CMAKE_GENERATOR}
          -P ${_consumer_src}/run_consumer.cmake)
set_tests_properties(consumer_add_subdirectory consumer_find_package PROPERTIES TIMEOUT 600)

# ---- compile-fail tests (issue 12) -----------------------------------------------------------
# Broken layouts that must fail to compile with one error naming the offending entry, checked
# against what GCC and clang print (tests/compile_fail/CMakeLists.txt).
add_subdirectory(compile_fail)
add_subdirectory(layout_cpp)

# FAISS reads deepsig's IndexBinaryFlat files (issue 11); tests/faiss/ builds nothing without FAISS.
add_subdirectory(faiss)
