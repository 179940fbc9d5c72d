cmake_minimum_required(VERSION 3.21)

# The version lives in include/deepsig/config.hpp; read it so there is one source of truth.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/deepsig/config.hpp" _deepsig_config)
string(REGEX MATCH "DEEPSIG_VERSION_MAJOR ([0-9]+)" _ "${_deepsig_config}")
set(_deepsig_major ${CMAKE_MATCH_1})
string(REGEX MATCH "DEEPSIG_VERSION_MINOR ([0-9]+)" _ "${_deepsig_config}")
set(_deepsig_minor ${CMAKE_MATCH_1})
string(REGEX MATCH "DEEPSIG_VERSION_PATCH ([0-9]+)" _ "${_deepsig_config}")
set(_deepsig_patch ${CMAKE_MATCH_1})

project(deepsig
  VERSION ${_deepsig_major}.${_deepsig_minor}.${_deepsig_patch}
  DESCRIPTION "Deep signatures for indexing and retrieval of motion capture (header-only C++20)"
  LANGUAGES CXX)

option(DEEPSIG_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(DEEPSIG_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(DEEPSIG_BUILD_EXAMPLES "Build the example programs (the deepsig command)" ${PROJECT_IS_TOP_LEVEL})
option(DEEPSIG_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(DEEPSIG_INSTALL "Generate the install target" ${PROJECT_IS_TOP_LEVEL})
option(DEEPSIG_WERROR "Treat warnings as errors in deepsig's own targets" OFF)
set(DEEPSIG_SANITIZE "" CACHE STRING "Sanitizers for deepsig's own targets, e.g. address,undefined")
option(DEEPSIG_BENCH_NATIVE "Compile the benchmarks (only) with -march=native" OFF)

include(GNUInstallDirs)

# ---- the library: one INTERFACE target ------------------------------------------------------
add_library(deepsig INTERFACE)
add_library(deepsig::deepsig ALIAS deepsig)
target_compile_features(deepsig INTERFACE cxx_std_20)
target_include_directories(deepsig INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
find_package(Threads REQUIRED)
target_link_libraries(deepsig INTERFACE Threads::Threads)

# ---- flags for our own targets only (never on the interface target) ------------------------
function(deepsig_target_defaults target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wconversion)
    if(DEEPSIG_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
    if(DEEPSIG_SANITIZE)
      target_compile_options(${target} PRIVATE -fsanitize=${DEEPSIG_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
      target_link_options(${target} PRIVATE -fsanitize=${DEEPSIG_SANITIZE})
    endif()
  elseif(MSVC)
    target_compile_options(${target} PRIVATE /W4 $<$<BOOL:${DEEPSIG_WERROR}>:/WX>)
  endif()
endfunction()

# Examples first: the tests drive the `deepsig` command when it is built.
if(DEEPSIG_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DEEPSIG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEEPSIG_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(DEEPSIG_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# ---- install, export, package config -------------------------------------------------------
if(DEEPSIG_INSTALL)
  include(CMakePackageConfigHelpers)
  set(DEEPSIG_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/deepsig")
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS deepsig EXPORT deepsigTargets)
  install(EXPORT deepsigTargets NAMESPACE deepsig:: DESTINATION ${DEEPSIG_CMAKE_DIR})
  configure_package_config_file(cmake/deepsigConfig.cmake.in
    "${CMAKE_CURRENT_BINARY_DIR}/deepsigConfig.cmake"
    INSTALL_DESTINATION ${DEEPSIG_CMAKE_DIR})
  # A header-only library is architecture independent.
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/deepsigConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/deepsigConfig.cmake"
                "${CMAKE_CURRENT_BINARY_DIR}/deepsigConfigVersion.cmake"
          DESTINATION ${DEEPSIG_CMAKE_DIR})
  # Build-tree export, so a consumer can point deepsig_DIR at this build folder.
  export(EXPORT deepsigTargets NAMESPACE deepsig:: FILE "${CMAKE_CURRENT_BINARY_DIR}/deepsigTargets.cmake")
endif()
