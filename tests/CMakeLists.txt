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

foreach(src IN LISTS DEEPSIG_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(stage ${dir} NAME)
  set(target ${stage}_${name})
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    DEEPSIG_ENABLE_ASSERTS=1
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

# The GEMM kernels differ by instruction set (register tile 6 x 8 with pre-broadcast A at SSE2,
# 6 x 16 at AVX2, 10 x 32 at AVX-512; A read in place from AVX on), and a default build compiles
# only the baseline one. Where the compiler can target them and this machine can run them (a
# probe program decides at configure time), the tests of the code that depends on the kernel
# flavour are built again for AVX2 (x86-64-v3) and AVX-512 (x86-64-v4), test names prefixed
# "avx2." and "avx512.". The library target itself never gets these flags.
set(DEEPSIG_ISA_TESTS math/test_gemm.cpp math/test_random.cpp learn/test_rbm.cpp learn/test_encoder.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  foreach(isa IN ITEMS avx2 avx512)
    if(isa STREQUAL "avx2")
      set(_isa_flag "-march=x86-64-v3")
    else()
      set(_isa_flag "-march=x86-64-v4")
    endif()
    try_run(_isa_run _isa_compile "${CMAKE_CURRENT_BINARY_DIR}/isa_probe_${isa}"
            "${CMAKE_CURRENT_SOURCE_DIR}/isa/isa_probe.cpp" COMPILE_DEFINITIONS ${_isa_flag})
    if(NOT _isa_compile OR NOT _isa_run EQUAL 0)
      message(STATUS "deepsig: ${isa} tests skipped (compiler or CPU without ${_isa_flag})")
      continue()
    endif()
    foreach(rel IN LISTS DEEPSIG_ISA_TESTS)
      get_filename_component(name ${rel} NAME_WE)
      get_filename_component(stage ${rel} DIRECTORY)
      set(target ${stage}_${name}_${isa})
      add_executable(${target} ${rel})
      target_link_libraries(${target} PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
      target_compile_definitions(${target} PRIVATE DEEPSIG_ENABLE_ASSERTS=1
        DEEPSIG_TEST_DATA_DIR="${DEEPSIG_TEST_DATA_DIR}" DEEPSIG_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
      target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_options(${target} PRIVATE ${_isa_flag})
      deepsig_target_defaults(${target})
      gtest_discover_tests(${target} TEST_PREFIX "${isa}." DISCOVERY_TIMEOUT 60)
    endforeach()
  endforeach()
endif()

# The ODR test: two translation units that both include everything, linked together.
add_executable(odr_test odr/odr_a.cpp odr/odr_b.cpp)
target_link_libraries(odr_test PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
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
